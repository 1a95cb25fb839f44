//! Recovery after saturation: an ADRC channel held against its bound, for a
//! short and for a long time, recovers no slower than the same loop started
//! fresh from the plant's state at the moment the saturation ends.
//!
//! # What winding up means here
//! A channel sits on its reference `r` (bumpless reset), on the exact
//! sampled plant `b·ẏ = sat(u) + d` (eq. 27). A drag `d = ∓κ·limit`,
//! `κ ∈ [1.2, 2.5]`, beyond what the channel can give, acts for `S`
//! samples: the input sits on its bound and the output drifts away from
//! `r`. Then the drag stops. The *recovery* `R(S)` is the number of samples
//! from that moment until `|y − r|` stays within a band (2 % of the drift
//! of the short saturation, the same band for both durations of a case).
//!
//! The *baseline* `F(S)` is the recovery of the same configuration, on the
//! same plant, from the same output, with a fresh state: reset bumplessly
//! to the measured output with no input acting (so its observer knows the
//! output and that no disturbance is left, and its integral is empty). With
//! `scale = 1/(ω_c T) + 1/(1 − ρ)` samples (the loop's and the observer's
//! time scales, `ρ` the modulus of the observer's double pole), a channel
//! *winds up* when it does not recover at all, when
//! `R(S) > 1.05·F(S) + 30·scale + 20` (what unlearning the drag, which the
//! baseline was told of, costs, 20.8 scales at worst over 2 000 random
//! cases), or when the long saturation costs more beyond its baseline than
//! the short one: `R − F` grown by more than `0.05·F + 4·scale + 20`
//! (2.3 scales at worst). The short saturation lasts
//! `5/(ω_o·T) + 1/(ω_c·T)` samples (the observer has seen the drag, the
//! loop has saturated), the long one ten times that, so a state that keeps
//! growing while saturated (an integral, an estimate fed the wrong input)
//! shows in the long one.
//!
//! A longer saturation leaves the plant further away, and the way back at
//! full input takes longer: the baseline starts from that same farther
//! output, so this is not counted as wind-up.

mod common;

use adrc::{
    Adrc, AdrcConfig, Channel, Discretization, ObserverGains, PiGains, PlantConfig,
    SaturatedScalarPlant,
};
use common::{c, f};
use nalgebra::RealField;
use proptest::prelude::*;

/// One random configuration and saturation.
#[derive(Debug, Clone, Copy)]
struct Case {
    /// `b` (kg or kg·m²)
    inertia: f64,
    /// `T` (s)
    period: f64,
    /// `ω_c·T`, `ω_o·T`
    wc_t: f64,
    wo_t: f64,
    euler: bool,
    /// `limit/b`: the full input's acceleration (m/s² or rad/s²)
    accel: f64,
    /// the drag, in units of the limit, signed
    kappa: f64,
    /// `r` (m/s or rad/s)
    reference: f64,
}

impl Case {
    fn limit(&self) -> f64 {
        self.accel * self.inertia
    }

    fn config<T: RealField + Copy>(&self) -> AdrcConfig<T> {
        AdrcConfig {
            inertia: c(self.inertia),
            controller: PiGains::Bandwidth {
                omega_c: c(self.wc_t / self.period),
            },
            observer: ObserverGains::Bandwidth {
                omega_o: c(self.wo_t / self.period),
            },
            discretization: if self.euler {
                Discretization::ForwardEuler
            } else {
                Discretization::ZeroOrderHold
            },
            output_limit: Some(c(self.limit())),
            plausibility: Default::default(),
            actuator: Default::default(),
        }
    }

    fn short(&self) -> usize {
        (5.0 / self.wo_t + 1.0 / self.wc_t).ceil() as usize
    }
}

/// ω_c T from 0.002 to 0.5 (log-uniform), ω_o/ω_c from 2 to 10 (for
/// forward Euler within its bound ω_o T < 2), periods from 1 ms to 50 ms,
/// inertias from 0.05 to 200, full-input accelerations from 0.1 to 100
/// (units/s²), references from 0.05 to 5 units of either sign.
fn case() -> impl Strategy<Value = Case> {
    let log = |lo: f64, hi: f64| (lo.ln()..hi.ln()).prop_map(f64::exp);
    (
        (log(0.05, 200.0), log(0.001, 0.05), log(0.002, 0.5)),
        (0.0..1.0_f64, any::<bool>(), log(0.1, 100.0)),
        (1.2..2.5_f64, any::<bool>(), log(0.05, 5.0), any::<bool>()),
    )
        .prop_map(
            |((inertia, period, wc_t), (u, euler, accel), (kappa, up, r, positive))| {
                let most = if euler { (1.95 / wc_t).min(10.0) } else { 10.0 };
                Case {
                    inertia,
                    period,
                    wc_t,
                    wo_t: wc_t * (2.0 + u * (most - 2.0)),
                    euler,
                    accel,
                    kappa: if up { kappa } else { -kappa },
                    reference: if positive { r } else { -r },
                }
            },
        )
}

/// `steps` samples of `channel` on `plant` against the constant drag `d`;
/// the plant's outputs.
fn run<T: RealField + Copy>(
    channel: &mut Adrc<T>,
    plant: &mut SaturatedScalarPlant<T>,
    r: f64,
    d: f64,
    steps: usize,
) -> Vec<f64> {
    let period = channel.period();
    (0..steps)
        .map(|_| {
            let y = plant.output();
            let out = channel.step(c(r), y);
            plant.advance(out.applied, T::zero(), period, |_| c(d));
            f(y)
        })
        .collect()
}

/// Samples until `|y − r| ≤ band` for the rest of the run; `None` if the
/// last sample is outside it.
fn settle(ys: &[f64], r: f64, band: f64) -> Option<usize> {
    match ys.iter().rposition(|y| (y - r).abs() > band) {
        None => Some(0),
        Some(i) if i + 1 < ys.len() => Some(i + 1),
        Some(_) => None,
    }
}

/// What one saturation of `samples` did.
#[derive(Debug)]
struct Recovery {
    /// the plant's distance from the reference when the drag stops
    drift: f64,
    /// `R(S)` and `F(S)` (samples), `None`: not within the band at the end
    /// of the horizon
    channel: Option<usize>,
    fresh: Option<usize>,
}

fn saturate<T: RealField + Copy>(k: &Case, samples: usize, band: Option<f64>) -> Recovery {
    let config = k.config::<T>();
    let plant_config = PlantConfig {
        inertia: c::<T>(k.inertia),
        input_limit: None,
        panels: 1,
    };
    let mut channel = Adrc::new(&config, c(k.period)).unwrap();
    channel.reset(c(k.reference), T::zero()).unwrap();
    let mut plant = SaturatedScalarPlant::new(&plant_config, c(k.reference)).unwrap();
    run(
        &mut channel,
        &mut plant,
        k.reference,
        k.kappa * k.limit(),
        samples,
    );
    let y = plant.output();
    let drift = (k.reference - f(y)).abs();
    let band = band.unwrap_or(0.02 * drift);
    // the way back at full input, twice over, and a hundred of the loop's
    // time scales to settle in
    let back = drift / (k.accel * k.period);
    let horizon = (2.0 * back + 100.0 * scale(k) + 100.0) as usize;
    let after = run(&mut channel, &mut plant, k.reference, 0.0, horizon);
    let mut fresh = Adrc::new(&config, c(k.period)).unwrap();
    fresh.reset(y, T::zero()).unwrap();
    let mut plant = SaturatedScalarPlant::new(&plant_config, y).unwrap();
    let baseline = run(&mut fresh, &mut plant, k.reference, 0.0, horizon);
    Recovery {
        drift,
        channel: settle(&after, k.reference, band),
        fresh: settle(&baseline, k.reference, band),
    }
}

/// The loop's own time scale (samples): `1/(ω_c T)` for the feedback and
/// `1/(1 − ρ)` for the observer, `ρ` the modulus of its double pole
/// (`e^{−ω_o T}` sampled exactly, `|1 − ω_o T|` by forward Euler).
fn scale(k: &Case) -> f64 {
    let rho = if k.euler {
        (1.0 - k.wo_t).abs()
    } else {
        (-k.wo_t).exp()
    };
    1.0 / k.wc_t + 1.0 / (1.0 - rho)
}

/// For the short and the long saturation of `k`: the channel recovers,
/// `R(S) ≤ 1.05·F(S) + 30·scale + 20`, and the long one costs no more
/// beyond its baseline than the short one did beyond its own, within
/// `0.05·F + 4·scale + 20`. The worst `R/F`.
fn no_windup<T: RealField + Copy>(k: &Case) -> Result<f64, TestCaseError> {
    let short = saturate::<T>(k, k.short(), None);
    let band = 0.02 * short.drift;
    let long = saturate::<T>(k, 10 * k.short(), Some(band));
    let scale = scale(k);
    let mut worst = 0.0_f64;
    let mut excess = [0.0; 2];
    for (i, (name, rec)) in [("short", &short), ("long", &long)].into_iter().enumerate() {
        let fresh = rec.fresh.ok_or_else(|| {
            TestCaseError::fail(format!("{name}: the fresh loop did not settle: {rec:?}"))
        })?;
        let channel = rec.channel.ok_or_else(|| {
            TestCaseError::fail(format!("{name}: no recovery after the saturation: {rec:?}"))
        })?;
        let (channel, fresh) = (channel as f64, fresh as f64);
        prop_assert!(
            channel <= 1.05 * fresh + 30.0 * scale + 20.0,
            "{}: {} samples to recover against {} fresh ({:?})",
            name,
            channel,
            fresh,
            rec
        );
        excess[i] = channel - fresh;
        worst = worst.max(channel / fresh.max(1.0));
    }
    let fresh = long.fresh.unwrap_or(0) as f64;
    prop_assert!(
        excess[1] <= excess[0] + 0.05 * fresh + 4.0 * scale + 20.0,
        "the long saturation costs {} samples beyond its baseline, the short {}: {:?} {:?}",
        excess[1],
        excess[0],
        short,
        long
    );
    Ok(worst)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn no_windup_after_saturation_f64(k in case()) {
        no_windup::<f64>(&k)?;
    }

    #[test]
    fn no_windup_after_saturation_f32(k in case()) {
        no_windup::<f32>(&k)?;
    }
}
