//! The vehicle: rigid body, two tracks, traction, sensors.

use super::ground::{Ground, Side};
use super::random::Rng;
use crate::{KalmanConfig, MixerConfig, SaturationPolicy, VelocityKalman};

const G: f64 = 9.81;

/// Physical parameters (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleParams {
    /// Mass `m` (kg).
    pub mass: f64,
    /// Yaw inertia `J` (kg·m²) at this mass; it scales with the mass.
    pub inertia: f64,
    /// Distance `D` between the tracks (m).
    pub track_spacing: f64,
    /// Sprocket diameter `d` (m), as in [`MixerConfig`](crate::MixerConfig):
    /// a track torque `τᵢ` pushes with `Fᵢ = 2τᵢ/d`.
    pub sprocket_diameter: f64,
    /// Track contact length `L` (m).
    pub contact_length: f64,
    /// Shear deformation modulus `K` of the ground (m).
    pub shear_modulus: f64,
    /// Lateral friction as a fraction of the longitudinal.
    pub lateral_ratio: f64,
    /// Rolling-resistance coefficient.
    pub rolling: f64,
    /// Mass of one track with its motor, reflected to the track (kg).
    pub track_mass: f64,
    /// Viscous drivetrain loss per track (N per m/s).
    pub track_damping: f64,
    /// Motor torque limit `τ_max` (N·m).
    pub torque_limit: f64,
    /// Speed below which slip and sliding directions are smoothed (m/s).
    pub slip_speed: f64,
}

impl VehicleParams {
    /// The paper's lab robot (Section 5): `m = 7.7 kg`, `J = 0.2 kg·m²`,
    /// `F_max = 83.33 N` and `τ̄max = 24.17 N·m`, which with a 6 cm sprocket
    /// diameter (assumed) give `τ_max = 1.25 N·m` and `D = 0.58 m`. Track and
    /// ground constants are typical values for rubber-like tracks on a
    /// smooth floor (Wong, ch. 2): `L = 0.30 m`, `K = 1.5 cm`.
    #[must_use]
    pub fn paper_robot() -> Self {
        Self {
            mass: 7.7,
            inertia: 0.2,
            track_spacing: 2.0 * 24.17 / 83.33,
            sprocket_diameter: 0.06,
            contact_length: 0.30,
            shear_modulus: 0.015,
            lateral_ratio: 0.5,
            rolling: 0.03,
            track_mass: 0.6,
            track_damping: 0.5,
            torque_limit: 83.33 * 0.06 / 4.0,
            slip_speed: 0.05,
        }
    }

    /// The six-wheel skid-drive robot of Section 4.2: `m = 150 kg`,
    /// `J = 10 kg·m²`; the wheels modelled as two contact strips. Not given
    /// by the paper, and assumed: 0.6 m track width, 0.7 m wheelbase, 0.2 m
    /// wheel diameter, 40 N·m per side, tyre shear modulus 2 cm.
    #[must_use]
    pub fn skid_drive() -> Self {
        Self {
            mass: 150.0,
            inertia: 10.0,
            track_spacing: 0.6,
            sprocket_diameter: 0.2,
            contact_length: 0.7,
            shear_modulus: 0.02,
            lateral_ratio: 0.6,
            rolling: 0.02,
            track_mass: 12.0,
            track_damping: 2.0,
            torque_limit: 40.0,
            slip_speed: 0.05,
        }
    }

    /// The mixer of a controller for this vehicle: its sprocket diameter,
    /// track spacing and motor limit, saturating each track
    /// ([`SaturationPolicy::PerTrack`], eq. 12).
    #[must_use]
    pub fn mixer(&self) -> MixerConfig<f64> {
        MixerConfig {
            sprocket_diameter: self.sprocket_diameter,
            track_spacing: self.track_spacing,
            torque_limit: self.torque_limit,
            policy: SaturationPolicy::PerTrack,
        }
    }
}

/// Full state: pose in the world, velocities in the body frame, track speeds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleState {
    /// Position (m).
    pub x: f64,
    /// Position (m).
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
    /// Forward velocity `v` (m/s).
    pub v: f64,
    /// Lateral velocity (m/s), from skidding.
    pub vy: f64,
    /// Yaw rate `ω` (rad/s).
    pub omega: f64,
    /// Left and right track speeds (m/s), what the encoders see.
    pub tracks: [f64; 2],
}

/// A planar tracked vehicle on a [`Ground`].
#[derive(Debug, Clone)]
pub struct TrackedVehicle {
    params: VehicleParams,
    mass: f64,
    state: VehicleState,
    /// body-frame longitudinal acceleration at the last step (m/s²)
    accel: f64,
}

/// What every stage of one integration step shares: the mass is held
/// over the step, and so are the motor torques.
#[derive(Clone, Copy)]
struct Held {
    /// Yaw inertia at the current mass (kg·m²).
    j: f64,
    /// Half the track spacing (m).
    half: f64,
    /// Normal load on each track (N).
    n: f64,
    /// Each track's sprocket push `2τ/d` (N).
    push: [f64; 2],
    /// Where along the track the ground is sampled: rear, middle, front
    /// (m from the middle).
    along: [f64; 3],
}

/// Time derivative of the state, and the longitudinal acceleration.
struct Rates {
    d: [f64; 8],
    accel: f64,
}

impl TrackedVehicle {
    /// At rest at the origin, heading along `x`.
    #[must_use]
    pub fn new(params: VehicleParams) -> Self {
        Self {
            params,
            mass: params.mass,
            state: VehicleState::default(),
            accel: 0.0,
        }
    }

    /// The state.
    #[must_use]
    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// Sets the state (for a start in motion).
    pub fn set_state(&mut self, state: VehicleState) {
        self.state = state;
    }

    /// Kinetic energy of body and tracks (J).
    #[must_use]
    pub fn kinetic_energy(&self) -> f64 {
        let s = &self.state;
        let j = self.params.inertia * self.mass / self.params.mass;
        0.5 * self.mass * (s.v * s.v + s.vy * s.vy)
            + 0.5 * j * s.omega * s.omega
            + 0.5 * self.params.track_mass * (s.tracks[0] * s.tracks[0] + s.tracks[1] * s.tracks[1])
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// Current mass (kg).
    #[must_use]
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Changes the mass (loading, unloading); the inertia follows.
    pub fn set_mass(&mut self, mass: f64) {
        if mass.is_finite() && mass > 0.0 {
            self.mass = mass;
        }
    }

    /// Longitudinal acceleration in the body frame at the last step (m/s²),
    /// what an accelerometer on flat ground measures.
    #[must_use]
    pub fn acceleration(&self) -> f64 {
        self.accel
    }

    /// Traction force of one track at slip velocity `dv` (track minus
    /// ground), for `μN` and the speeds that set the slip ratio.
    #[must_use]
    pub fn traction(&self, mu_n: f64, track: f64, ground: f64) -> f64 {
        let p = &self.params;
        let s = (track - ground) / track.abs().max(ground.abs()).max(p.slip_speed);
        let x = s.abs() * p.contact_length / p.shear_modulus;
        // 1 − (1 − e^{−x})/x, with its series near 0
        let shape = if x < 1e-4 {
            x / 2.0 - x * x / 6.0
        } else {
            1.0 + (-x).exp_m1() / x
        };
        mu_n * shape * s.signum()
    }

    /// Advances by `h` seconds with the track torques `[left, right]`
    /// (clipped to the motor limit) held.
    ///
    /// Generic over the ground, so that a concrete ground's six queries per
    /// stage are inlined; a `&dyn Ground` works as before.
    pub fn step<G: Ground + ?Sized>(&mut self, torques: [f64; 2], h: f64, ground: &G) {
        let lim = self.params.torque_limit;
        let tau = torques.map(|t| {
            if t.is_finite() {
                t.clamp(-lim, lim)
            } else {
                0.0
            }
        });
        let p = &self.params;
        let m = self.mass;
        // what the four stages share, computed once a step: each is the
        // expression a stage would evaluate, so where it is evaluated
        // changes no number
        let held = Held {
            j: p.inertia * m / p.mass,
            half: p.track_spacing / 2.0,
            n: m * G / 2.0,
            push: tau.map(|t| 2.0 * t / p.sprocket_diameter),
            along: [-0.5, 0.0, 0.5].map(|a| a * p.contact_length),
        };
        let s0 = self.pack();
        let k1 = self.rates(&s0, &held, ground);
        let k2 = self.rates(&add(&s0, &k1.d, h / 2.0), &held, ground);
        let k3 = self.rates(&add(&s0, &k2.d, h / 2.0), &held, ground);
        let k4 = self.rates(&add(&s0, &k3.d, h), &held, ground);
        let s: [f64; 8] = core::array::from_fn(|i| {
            s0[i] + h / 6.0 * (k1.d[i] + 2.0 * k2.d[i] + 2.0 * k3.d[i] + k4.d[i])
        });
        self.accel = (k1.accel + 2.0 * k2.accel + 2.0 * k3.accel + k4.accel) / 6.0;
        self.unpack(&s);
    }

    fn pack(&self) -> [f64; 8] {
        let s = &self.state;
        [
            s.x,
            s.y,
            s.theta,
            s.v,
            s.vy,
            s.omega,
            s.tracks[0],
            s.tracks[1],
        ]
    }

    fn unpack(&mut self, s: &[f64; 8]) {
        self.state = VehicleState {
            x: s[0],
            y: s[1],
            theta: s[2],
            v: s[3],
            vy: s[4],
            omega: s[5],
            tracks: [s[6], s[7]],
        };
    }

    fn rates<G: Ground + ?Sized>(&self, s: &[f64; 8], held: &Held, ground: &G) -> Rates {
        let p = &self.params;
        let (x, y, th, v, vy, w) = (s[0], s[1], s[2], s[3], s[4], s[5]);
        let m = self.mass;
        let Held {
            j,
            half,
            n,
            push,
            along,
        } = *held;
        let (st, ct) = th.sin_cos();
        let mut force = [0.0; 2];
        let mut resist = [0.0; 2];
        let mut mu_mean = 0.0;
        let mut track_rate = [0.0; 2];
        for (i, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let lateral = if i == 0 { half } else { -half };
            // ground speed under the track, and friction sampled at its
            // front, middle and rear
            let ground_speed = v - w * lateral;
            let (mut mu, mut extra) = (0.0, 0.0);
            for bx in along {
                let (px, py) = (x + bx * ct - lateral * st, y + bx * st + lateral * ct);
                let (friction, resistance) = ground.sample(side, px, py);
                mu += friction / 3.0;
                extra += resistance / 3.0;
            }
            mu_mean += mu / 2.0;
            let track = s[6 + i];
            force[i] = self.traction(mu * n, track, ground_speed);
            resist[i] = (p.rolling + extra) * n * (ground_speed / p.slip_speed).tanh();
            track_rate[i] = (push[i] - force[i] - p.track_damping * track) / p.track_mass;
        }
        let lat_n = p.lateral_ratio * mu_mean * 2.0 * n;
        let f_lat = -lat_n * (vy / p.slip_speed).tanh();
        let skid =
            -lat_n * p.contact_length / 4.0 * (w * p.contact_length / (2.0 * p.slip_speed)).tanh();
        let fx = force[0] + force[1] - resist[0] - resist[1];
        let accel = fx / m;
        Rates {
            d: [
                v * ct - vy * st,
                v * st + vy * ct,
                w,
                accel + w * vy,
                f_lat / m - w * v,
                (half * (force[1] - force[0]) - half * (resist[1] - resist[0]) + skid) / j,
                track_rate[0],
                track_rate[1],
            ],
            accel,
        }
    }
}

fn add(s: &[f64; 8], d: &[f64; 8], h: f64) -> [f64; 8] {
    core::array::from_fn(|i| s[i] + h * d[i])
}

/// The robot's sensors (Section 5): gyro (0.07 °/s RMS), encoders on the
/// tracks (they see track speed, so slip corrupts them), accelerometer
/// (0.0098 m/s² RMS), and a Kalman filter fusing the last two into `v`.
#[derive(Debug, Clone)]
pub struct Sensors {
    rng: Rng,
    gyro_noise: f64,
    accel_noise: f64,
    encoder_noise: f64,
    kalman: VelocityKalman<f64>,
}

/// One reading of all sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// Gyro yaw rate (rad/s).
    pub omega: f64,
    /// Encoder speed `(V_l + V_r)/2` (m/s).
    pub encoder: f64,
    /// Longitudinal acceleration (m/s²).
    pub accel: f64,
    /// The Kalman filter's `v` (m/s).
    pub v: f64,
}

impl Sensors {
    /// The paper's noise levels, sampled every `period` s; the encoders get
    /// 2 mm/s RMS of quantization noise.
    #[must_use]
    pub fn paper(period: f64, seed: u64) -> Self {
        let (accel_noise, encoder_noise) = (0.0098, 0.002);
        let kalman = VelocityKalman::new(&KalmanConfig {
            period,
            accel_noise,
            // the filter trusts the encoders less than their noise: slip
            encoder_noise: 0.02,
            max_acceleration: None,
        })
        .expect("valid filter");
        Self {
            rng: Rng::new(seed),
            gyro_noise: 0.07_f64.to_radians(),
            accel_noise,
            encoder_noise,
            kalman,
        }
    }

    /// Reads the vehicle.
    pub fn read(&mut self, vehicle: &TrackedVehicle) -> Reading {
        let s = vehicle.state();
        let omega = s.omega + self.gyro_noise * self.rng.normal();
        let encoder = (s.tracks[0] + s.tracks[1]) / 2.0 + self.encoder_noise * self.rng.normal();
        let accel = vehicle.acceleration() + self.accel_noise * self.rng.normal();
        let v = self.kalman.update(accel, encoder);
        Reading {
            omega,
            encoder,
            accel,
            v,
        }
    }
}
