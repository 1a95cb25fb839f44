//! The simulator's physics and the protocols' metrics.
#![cfg(feature = "sim")]

use adrc::sim::{
    mean_error, pmae, rms, rounded_l, Ground, ObstacleGround, PurePursuit, ReferenceSchedule, Side,
    SplitGround, TrackedVehicle, UniformGround, VehicleParams, VehicleState,
};
use adrc::{KalmanConfig, VelocityKalman};

const FIRM: UniformGround = UniformGround { friction: 0.8 };

fn drive(vehicle: &mut TrackedVehicle, torques: [f64; 2], seconds: f64, ground: &dyn Ground) {
    let h = 1e-4;
    for _ in 0..(seconds / h) as usize {
        vehicle.step(torques, h, ground);
    }
}

#[test]
fn straight_line_follows_the_kinematics() {
    let mut robot = TrackedVehicle::new(VehicleParams::paper_robot());
    drive(&mut robot, [0.3, 0.3], 3.0, &FIRM);
    let s = *robot.state();
    assert!(
        s.theta.abs() < 1e-9 && s.y.abs() < 1e-9 && s.omega.abs() < 1e-9,
        "{s:?}"
    );
    // the tracks slip a little to transmit the force: a few per cent
    let slip = (s.tracks[0] - s.v) / s.tracks[0];
    assert!(
        s.v > 0.1 && slip > 0.0 && slip < 0.05,
        "v {} slip {slip}",
        s.v
    );
    // and the distance matches the integral of the speed (one step lags)
    assert!(s.x > 0.0 && s.x < 3.0 * s.v);
}

#[test]
fn turning_without_skid_resistance_follows_the_kinematics() {
    // short contact patches: the skid moment μ_lat·N·L/4 nearly vanishes
    // while the lateral force still holds the robot on its circle
    let mut params = VehicleParams::paper_robot();
    params.contact_length = 0.01;
    params.shear_modulus = 0.0005;
    let mut robot = TrackedVehicle::new(params);
    drive(&mut robot, [0.1, 0.14], 4.0, &FIRM);
    let s = *robot.state();
    // with little slip, ω = (V_r − V_l)/D and v = (V_l + V_r)/2
    let omega_k = (s.tracks[1] - s.tracks[0]) / params.track_spacing;
    let v_k = (s.tracks[0] + s.tracks[1]) / 2.0;
    assert!(
        (s.omega - omega_k).abs() < 0.03 * omega_k.abs(),
        "{} vs {omega_k}",
        s.omega
    );
    assert!((s.v - v_k).abs() < 0.03 * v_k, "{} vs {v_k}", s.v);
    assert!(s.omega > 0.0, "more right-track torque turns left");
}

#[test]
fn skid_resistance_makes_turning_harder() {
    let free = {
        let mut p = VehicleParams::paper_robot();
        p.lateral_ratio = 0.0;
        let mut r = TrackedVehicle::new(p);
        drive(&mut r, [-0.4, 0.4], 2.0, &FIRM);
        r.state().omega
    };
    let mut r = TrackedVehicle::new(VehicleParams::paper_robot());
    drive(&mut r, [-0.4, 0.4], 2.0, &FIRM);
    assert!(
        r.state().omega < 0.8 * free,
        "{} vs {free}",
        r.state().omega
    );
}

#[test]
fn coasting_loses_energy() {
    let mut robot = TrackedVehicle::new(VehicleParams::paper_robot());
    robot.set_state(VehicleState {
        v: 0.5,
        omega: 0.4,
        tracks: [0.5 - 0.4 * 0.29, 0.5 + 0.4 * 0.29],
        ..Default::default()
    });
    let mut energy = robot.kinetic_energy();
    for _ in 0..20_000 {
        robot.step([0.0, 0.0], 1e-4, &FIRM);
        let e = robot.kinetic_energy();
        assert!(e <= energy * (1.0 + 1e-9), "energy grew: {e} > {energy}");
        energy = e;
    }
    assert!(
        energy < 0.05 * 0.5 * 7.7 * 0.25,
        "still {energy} J after 2 s"
    );
}

#[test]
fn traction_never_exceeds_friction() {
    let robot = TrackedVehicle::new(VehicleParams::paper_robot());
    for (track, ground) in [
        (1.0, 0.0),
        (0.0, 1.0),
        (0.3, 0.29),
        (-2.0, 3.0),
        (0.0, 0.0),
        (1e-6, 0.0),
    ] {
        let f = robot.traction(10.0, track, ground);
        assert!(f.abs() <= 10.0 && f.is_finite(), "{track} {ground}: {f}");
        assert!(f * (track - ground) >= 0.0, "traction opposes the slip");
    }
}

#[test]
fn a_heavier_robot_accelerates_less() {
    let accel = |mass: f64| {
        let mut r = TrackedVehicle::new(VehicleParams::paper_robot());
        r.set_mass(mass);
        drive(&mut r, [0.2, 0.2], 0.5, &FIRM);
        r.state().v
    };
    let (light, heavy) = (accel(7.7), accel(15.4));
    assert!(
        heavy < 0.6 * light && heavy > 0.4 * light,
        "{light} vs {heavy}"
    );
}

#[test]
fn grounds_put_their_obstacles_where_they_say() {
    let path = rounded_l(1.5, 0.5);
    let b = ObstacleGround::loose_one_side(0.6, 0.15, &path, 0.29, 10, 1);
    assert_eq!(b.patches.len(), 10);
    for p in &b.patches {
        // on the line of the right track: 0.29 m from the path
        let d = path
            .iter()
            .map(|q| (q.0 - p.x).hypot(q.1 - p.y))
            .fold(f64::MAX, f64::min);
        assert!((d - 0.29).abs() < 0.02, "{d}");
        assert_eq!(b.friction(Side::Right, p.x, p.y), 0.15);
    }
    assert_eq!(b.friction(Side::Left, -5.0, -5.0), 0.6);
    let c = ObstacleGround::fixed_both_sides(0.6, 0.25, &path, 0.29, 5, 2);
    assert_eq!(c.patches.len(), 10);
    assert!(c
        .patches
        .iter()
        .all(|p| c.resistance(Side::Left, p.x, p.y) >= 0.25));
    let split = SplitGround {
        left: 0.7,
        right: 0.08,
    };
    assert_eq!(
        (
            split.friction(Side::Left, 0.0, 0.0),
            split.friction(Side::Right, 0.0, 0.0)
        ),
        (0.7, 0.08)
    );
    // same seed, same ground
    assert_eq!(
        ObstacleGround::loose_one_side(0.6, 0.15, &path, 0.29, 10, 1),
        b
    );
}

#[test]
fn the_reference_schedule_draws_the_rounded_l() {
    let s = ReferenceSchedule::paper();
    assert!((s.duration() - 12.5).abs() < 1e-12);
    let (x, y, th) = s.pose(12.5);
    // 1.5 m, a quarter circle of radius 0.5 (0.314 × 2.5 = 0.785 m), 1.5 m
    // the paper's rounded 0.628 rad/s × 2.5 s is 1.570 rad, not quite π/2
    assert!((x - 2.0).abs() < 3e-3 && (y - 2.0).abs() < 3e-3, "{x} {y}");
    assert!((th - 1.57).abs() < 1e-12, "{th}");
    assert_eq!(s.at(6.0), (0.314, 0.628));
}

#[test]
fn metrics_by_hand() {
    let a = [(0.0, 0.0), (1.0, 0.0)];
    assert_eq!(pmae(&a, &a), 0.0);
    let b = [(0.0, 0.1), (1.0, -0.1)];
    assert!((pmae(&a, &b) - 0.1).abs() < 1e-15);
    assert!((mean_error(&[0.1, -0.1, 0.3]) - 0.1).abs() < 1e-15);
    assert!((rms(&[0.1, -0.1]) - 0.1).abs() < 1e-15);
}

#[test]
fn the_kalman_filter_beats_the_encoders() {
    let mut kf = VelocityKalman::new(&KalmanConfig {
        period: 0.01,
        accel_noise: 0.0098,
        encoder_noise: 0.02,
        max_acceleration: None,
    })
    .unwrap();
    let mut rng = adrc::sim::Rng::new(3);
    let (mut raw, mut fused) = (Vec::new(), Vec::new());
    for k in 0..2000 {
        let t = 0.01 * f64::from(k);
        let (v, a) = (0.3 * (0.5 * t).sin(), 0.15 * (0.5 * t).cos());
        let enc = v + 0.02 * rng.normal();
        let est = kf.update(a + 0.0098 * rng.normal(), enc);
        if k > 200 {
            raw.push(enc - v);
            fused.push(est - v);
        }
    }
    assert!(
        rms(&fused) < 0.5 * rms(&raw),
        "{} vs {}",
        rms(&fused),
        rms(&raw)
    );
    // NaN in, finite out
    assert!(kf.update(f64::NAN, f64::NAN).is_finite());
}

#[test]
fn pure_pursuit_reaches_the_end_of_the_path() {
    let mut follower = PurePursuit::new(rounded_l(1.5, 1.5), 0.8, 0.6);
    let (mut x, mut y, mut th) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut worst = 0.0_f64;
    for _ in 0..10_000 {
        let Some((v, w)) = follower.command(x, y, th) else {
            break;
        };
        x += 0.01 * v * th.cos();
        y += 0.01 * v * th.sin();
        th += 0.01 * w;
        worst = worst.max(follower.distance(x, y));
    }
    assert!((x - 3.0).abs() < 0.1 && (y - 3.0).abs() < 0.35, "{x} {y}");
    assert!(worst < 0.15, "{worst}");
}
