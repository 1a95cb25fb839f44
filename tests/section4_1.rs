//! The paper's Section 4.1, asserted: what the certificates say and what
//! the simulated loop does (the `section4_1` example prints the full table).

#[path = "../examples/section4_1/sim.rs"]
#[allow(dead_code)]
mod sim;

use adrc::{ClosedLoop, DisturbanceClass, SaturationQuery};
use sim::{d1, d2, run, Setup, J};
use std::f64::consts::PI;

const D1: DisturbanceClass<f64> = DisturbanceClass::BoundedRate { rate: 11.0 };
const D2: DisturbanceClass<f64> = DisturbanceClass::RateAndJumps {
    rate: 10.0,
    jump: 1.0,
    dwell: PI,
};
const A3_2: (f64, f64) = (10_010.0, 20_000.0);
const FIXED: (f64, f64) = (10_500.0, 1e6);

fn setup(kp: f64, ki: f64, (l, eta): (f64, f64), limit: Option<f64>, e0: f64) -> Setup {
    Setup {
        kp,
        ki,
        l,
        eta,
        limit,
        e0,
        x0: [0.01, 0.01],
    }
}

/// Fig. 7: both tunings meet the ultimate bound 0.01, certified and in
/// simulation (close to continuous time).
#[test]
fn tuned_pi_gains_meet_the_bound() {
    for (kp, ki, d, class, period) in [
        (4.2, 4.0, d1 as fn(f64) -> f64, D1, 4e-6),
        (82.0, 800.0, d2, D2, 1.25e-6),
    ] {
        let s = setup(kp, ki, FIXED, None, 0.0);
        let bound = ClosedLoop::new(J, kp, ki, FIXED.0, FIXED.1)
            .unwrap()
            .ultimate_bounds(&class)
            .unwrap();
        assert!(
            bound.tracking < 0.01,
            "kP {kp}: certified {}",
            bound.tracking
        );
        let r = run(&s, &d, 12.0, period, 1e-3);
        let ultimate = r.ultimate(&r.e, 0.5);
        assert!(
            ultimate <= bound.tracking,
            "kP {kp}: simulated {ultimate} > {}",
            bound.tracking
        );
        assert_eq!(r.saturated, 0);
    }
}

/// The sampled loop's certificate holds for the sampled simulation with no
/// slack, D1 included (where the continuous bound is attained and the
/// sampled loop's one-sample delay pushes |x̃₂| slightly past it).
#[test]
fn sampled_certificate_covers_the_simulation() {
    let period = 1e-4;
    for (d, class) in [(d1 as fn(f64) -> f64, D1), (d2, D2)] {
        let s = setup(4.2, 4.0, A3_2, None, 0.0);
        let mut s0 = s;
        s0.x0 = [0.0, 0.0]; // the certificate is from rest
        let bounds = s0
            .config()
            .sampled_loop(period)
            .unwrap()
            .ultimate_bounds(&class)
            .unwrap();
        let r = run(&s0, &d, 20.0, period, period);
        let (e, est) = (r.ultimate(&r.e, 1.0), r.ultimate(&r.est, 1.0));
        assert!(
            e <= bounds.tracking * (1.0 + 1e-9),
            "{e} > {}",
            bounds.tracking
        );
        assert!(
            est <= bounds.estimation * (1.0 + 1e-9),
            "{est} > {}",
            bounds.estimation
        );
    }
}

/// Fig. 8: a ramp disturbance cannot be cancelled by a bounded input: not
/// compatible, and the loop diverges.
#[test]
fn d1_against_a_bounded_input_diverges() {
    let s = setup(4.2, 4.0, A3_2, Some(5.0), 0.0);
    let lp = ClosedLoop::new(J, 4.2, 4.0, A3_2.0, A3_2.1).unwrap();
    let c = lp
        .compatibility(&SaturationQuery {
            class: D1,
            disturbance_bound: None,
            input_limit: 5.0,
            initial_error: 0.0,
            initial_estimation_error: [0.01, 0.01],
        })
        .unwrap();
    assert!(!c.compatible && c.worst_input.is_none());
    let r = run(&s, &d1, 20.0, 1e-5, 1e-2);
    assert!(r.saturated > 0);
    let late = r.e.last().unwrap().abs();
    assert!(late > 10.0, "|e(20)| = {late}");
}

/// Fig. 9 and the τ̄max = 1 case with `A3,2`: what the paper calls
/// compatible (τ̄max = 5) runs unsaturated in simulation, but the
/// certificate, which covers every disturbance of the class and every
/// initial error up to 1, cannot exclude saturation; against τ̄max = 1 both
/// agree that it saturates.
#[test]
fn d2_against_five_and_one() {
    let lp = ClosedLoop::new(J, 2.02, 0.2, A3_2.0, A3_2.1).unwrap();
    let query = |limit| SaturationQuery {
        class: D2,
        disturbance_bound: Some(2.0),
        input_limit: limit,
        initial_error: 1.0,
        initial_estimation_error: [0.01, 0.01],
    };
    let five = lp.compatibility(&query(5.0)).unwrap();
    assert!(!five.compatible);
    let r = run(
        &setup(2.02, 0.2, A3_2, Some(5.0), 1.0),
        &d2,
        30.0,
        1e-5,
        1e-2,
    );
    assert_eq!(r.saturated, 0, "max |u| {}", r.worst_u);
    assert!(r.worst_u < five.worst_input.unwrap());
    let one = lp.compatibility(&query(1.0)).unwrap();
    assert!(!one.compatible && one.max_initial_error.is_none());
    let r = run(
        &setup(2.02, 0.2, A3_2, Some(1.0), 1.0),
        &d2,
        30.0,
        1e-5,
        1e-2,
    );
    assert!(r.saturated > 0);
}

/// Section 4.1's design redone by search: with the observer fixed at `A3`
/// (`l = 10500`, `η = 10⁶`), the gentlest PI gains on a grid (`kP` from 0.1
/// to 10³, `kI` from 0.1 to 10⁴, 41 geometric steps each) that meet the
/// certified ultimate bound `|e| ≤ 0.01`: the least `kP` (the gain from
/// measurement noise to the input at high frequency), then the least `kI`,
/// beside the paper's hand-tuned gains; the winner is checked in
/// simulation. (The least certified effort `|u + d|` is no criterion here:
/// in continuous time without noise it falls as `kP` grows, to the grid's
/// end.) `cargo test --test section4_1 -- --nocapture redone`
#[test]
fn the_papers_design_redone() {
    let grid = |lo: f64, hi: f64, i: usize| lo * (hi / lo).powf(i as f64 / 40.0);
    for (name, paper, class, d, period) in [
        ("D1", (4.2, 4.0), D1, d1 as fn(f64) -> f64, 4e-6),
        ("D2", (82.0, 800.0), D2, d2, 1.25e-6),
    ] {
        let certify = |kp: f64, ki: f64| {
            ClosedLoop::new(J, kp, ki, FIXED.0, FIXED.1)
                .and_then(|lp| lp.ultimate_bounds(&class))
                .ok()
        };
        let theirs = certify(paper.0, paper.1).unwrap();
        let mut best: Option<(f64, f64, adrc::Bounds<f64>)> = None;
        for i in 0..=40 {
            for j in 0..=40 {
                let (kp, ki) = (grid(0.1, 1e3, i), grid(0.1, 1e4, j));
                if let Some(b) = certify(kp, ki) {
                    if b.tracking <= 0.01 && best.is_none_or(|(p, q, _)| (kp, ki) < (p, q)) {
                        best = Some((kp, ki, b));
                    }
                }
            }
        }
        let (kp, ki, ours) = best.unwrap();
        eprintln!(
            "{name}: paper kP {} kI {}: |e| ≤ {:.5}, |u + d| ≤ {:.4}; \
             searched kP {kp:.3} kI {ki:.3}: |e| ≤ {:.5}, |u + d| ≤ {:.4}",
            paper.0, paper.1, theirs.tracking, theirs.effort, ours.tracking, ours.effort
        );
        assert!(ours.tracking <= 0.01);
        // the searched gains in the simulated loop: within their bound
        let r = run(&setup(kp, ki, FIXED, None, 0.0), &d, 12.0, period, 1e-3);
        let ultimate = r.ultimate(&r.e, 0.5);
        assert!(
            ultimate <= ours.tracking,
            "{name}: {ultimate} > {}",
            ours.tracking
        );
    }
}
