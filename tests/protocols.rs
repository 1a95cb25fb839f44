//! The paper's protocols through the public `sim` API: the numbers the
//! `tracked_robot` example prints, the orderings `docs/reproduction.md`
//! states, and
//! the protocol on a robot and controller of the user's own.
#![cfg(feature = "sim")]

use adrc::sim::{
    Candidate, LabCase, LabProtocol, Metric, ReferenceSchedule, SkidCase, SkidProtocol,
};
use adrc::{ErrorKind, PiConfig, VelocityConfig};
use approx::assert_abs_diff_eq;

/// The example's printed cells carry four decimals.
const PRINTED: f64 = 5e-5;

#[test]
fn lab_case_a_reproduces_the_example_table() {
    let results = LabProtocol::paper()
        .run_all(
            &LabProtocol::paper_candidates(),
            &[LabCase::A],
            &[1, 2, 3],
            2,
        )
        .unwrap();
    let pi = results.candidate("PI").unwrap();
    let adrc = results.candidate("ADRC").unwrap();
    let (p, a) = (results.mean(pi, LabCase::A), results.mean(adrc, LabCase::A));
    // Tables 2-4, case A, as `tracked_robot` prints them
    assert_abs_diff_eq!(p.pmae, 0.0770, epsilon = PRINTED);
    assert_abs_diff_eq!(a.pmae, 0.1988, epsilon = PRINTED);
    assert_abs_diff_eq!(p.omega_mean, 0.0026, epsilon = PRINTED);
    assert_abs_diff_eq!(a.omega_mean, -0.0036, epsilon = PRINTED);
    assert_abs_diff_eq!(p.v_mean, 0.0052, epsilon = PRINTED);
    assert_abs_diff_eq!(a.v_mean, 0.0217, epsilon = PRINTED);
    assert_abs_diff_eq!(a.omega_rms, 0.1165, epsilon = PRINTED);
    // the finding of `docs/reproduction.md`: in simulation the paper's PI
    // beats its ADRC
    for metric in [Metric::Pmae, Metric::OmegaRms, Metric::VRms] {
        assert!(
            p.get(metric) < a.get(metric),
            "{metric:?}: PI {p:?} ADRC {a:?}"
        );
        assert!(results.improvement(adrc, pi, metric) < 0.0);
    }
    // one case run: the average is that case
    assert_eq!(results.average(adrc), a);
}

#[test]
fn skid_case_1_reproduces_the_example_table_and_adrc_holds_the_split_ground() {
    let candidates = SkidProtocol::paper_candidates();
    let [even, split] = SkidCase::paper();
    // case 1 ends on its own, well before the 60 s horizon
    let full = SkidProtocol::paper()
        .run_all(&candidates, &[even], 2)
        .unwrap();
    for (i, printed) in [0.3093, 0.0621, 0.0161].into_iter().enumerate() {
        assert_abs_diff_eq!(full.distance(i, 0), printed, epsilon = PRINTED);
    }
    // case 2 over its first 20 s: ADRC stays closest to the path (Table 1)
    let mut short = SkidProtocol::paper();
    short.horizon = 20.0;
    let r = short.run_all(&candidates, &[split], 2).unwrap();
    let adrc = r.distance(1, 0);
    assert!(adrc.is_finite() && adrc > 0.0);
    assert!(
        adrc < r.distance(0, 0) && adrc < r.distance(2, 0),
        "{:?}",
        (0..3).map(|i| r.distance(i, 0)).collect::<Vec<_>>()
    );
    assert!(r.runs.iter().all(|run| run.log.t.last() < Some(&20.0)));
}

/// A heavier robot of the user's own, collecting debris during a short run,
/// with its own ADRC next to the paper's PI.
fn own_robot() -> (LabProtocol, Vec<Candidate>) {
    let mut protocol = LabProtocol::paper();
    protocol.vehicle.mass = 9.0;
    protocol.schedule = ReferenceSchedule {
        pieces: [(1.0, 0.3, 0.0), (0.5, 0.314, 0.628), (1.0, 0.3, 0.0)],
    };
    protocol.mass_growth = 0.5;
    let mut adrc = VelocityConfig::<f64>::paper_experiment();
    adrc.linear.inertia = 9.0;
    let candidates = vec![
        Candidate::new(
            "PI",
            VelocityConfig::<f64, PiConfig<f64>>::paper_pi_baseline(),
        ),
        Candidate::new("ADRC, m = 9 kg", adrc),
    ];
    (protocol, candidates)
}

#[test]
fn own_robot_with_growing_mass_runs_and_the_split_over_threads_changes_nothing() {
    let (protocol, candidates) = own_robot();
    let one = protocol
        .run_all(&candidates, &LabCase::ALL, &[4, 5], 1)
        .unwrap();
    let three = protocol
        .run_all(&candidates, &LabCase::ALL, &[4, 5], 3)
        .unwrap();
    assert_eq!(one, three);
    assert_eq!(one.runs.len(), 2 * 3 * 2);
    for run in &one.runs {
        let m = run.metrics;
        for metric in [
            Metric::Pmae,
            Metric::OmegaMean,
            Metric::VMean,
            Metric::OmegaMae,
            Metric::VMae,
            Metric::OmegaRms,
            Metric::VRms,
        ] {
            assert!(m.get(metric).is_finite(), "{run:?}");
        }
        // the robot moved, and not off to nowhere
        assert!(m.pmae > 0.0 && m.pmae < 0.5, "{m:?}");
        // 250 samples at 100 Hz over 2.5 s, the mass growing from 9 kg to
        // 9·(1 + 0.5·2.49/2.5) kg at the last sample
        let mass = &run.log.mass;
        assert_eq!(mass.len(), 250);
        assert_abs_diff_eq!(mass[0], 9.0, epsilon = 1e-12);
        assert_abs_diff_eq!(mass[249], 9.0 * (1.0 + 0.5 * 2.49 / 2.5), epsilon = 1e-9);
        assert!(mass.windows(2).all(|w| w[1] > w[0]));
    }
    // the growing mass changes the run
    let mut constant = protocol.clone();
    constant.mass_growth = 0.0;
    let ground = constant.ground(LabCase::A, 4);
    let (still, _) = constant
        .run(&candidates[1].controller, ground.as_ref(), 4)
        .unwrap();
    let growing = one.run(1, LabCase::A, 4).unwrap().metrics;
    assert!((still.v_mean - growing.v_mean).abs() > 1e-6);
}

#[test]
fn a_refused_configuration_is_reported_with_its_parameter() {
    let (protocol, mut candidates) = own_robot();
    let mut bad = VelocityConfig::<f64>::paper_experiment();
    bad.period = 0.0;
    candidates.push(Candidate::new("bad", bad));
    let err = protocol
        .run_all(&candidates, &LabCase::ALL, &[1], 2)
        .unwrap_err();
    assert_eq!(
        (err.parameter, err.kind),
        ("period", ErrorKind::NonPositive)
    );
}

#[test]
fn a_cell_not_run_is_nan() {
    let (mut protocol, candidates) = own_robot();
    protocol.schedule.pieces = [(0.2, 0.3, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)];
    let r = protocol
        .run_all(&candidates[..1], &[LabCase::A], &[1], 1)
        .unwrap();
    assert!(r.mean(0, LabCase::A).pmae.is_finite());
    assert!(r.mean(0, LabCase::B).pmae.is_nan());
    assert!(r.mean(1, LabCase::A).v_rms.is_nan());
    assert!(r.run(0, LabCase::A, 2).is_none());
}

/// The certified row of `tracked_robot`, made from an identification run
/// through the sensors: the identified inertias are the body's plus the
/// tracks' (within 1.5 %, never the body's 7.7 kg and 0.2 kg·m²), the
/// tuning is certified over the ranges, and on case A its path error and
/// yaw-rate error are below PI's while its speed error is above, as
/// `docs/reproduction.md` reports.
#[test]
fn the_certified_row_from_an_identification_run() {
    use adrc::sim::{lab_loads, request, IdentificationProtocol, VehicleParams};
    let ident = IdentificationProtocol::paper();
    let id = ident.run(1).unwrap();
    let p = VehicleParams::paper_robot();
    let half = p.track_spacing / 2.0;
    let (m, j) = (
        p.mass + 2.0 * p.track_mass,
        p.inertia + 2.0 * p.track_mass * half * half,
    );
    assert!(
        (id.linear.inertia / m - 1.0).abs() < 0.015,
        "{}",
        id.linear.inertia
    );
    assert!(
        (id.angular.inertia / j - 1.0).abs() < 0.015,
        "{}",
        id.angular.inertia
    );
    let ranges = id.ranges(3.0, 0.01, 0.0).unwrap();
    // the protocol's stated ranges (3σ and 1 % for the slip bias, a margin
    // chosen from seeds 1-5 of tests/identify.rs) hold the truth on ten
    // seeds that margin was not chosen on
    for seed in 6..=15 {
        let (yaw, mass) = ident.run(seed).unwrap().ranges(3.0, 0.01, 0.0).unwrap();
        assert!(yaw.min <= j && j <= yaw.max, "seed {seed}: {yaw:?} ∌ {j}");
        assert!(
            mass.min <= m && m <= mass.max,
            "seed {seed}: {mass:?} ∌ {m}"
        );
    }
    let tuning = request(&ident, ranges, lab_loads()).tune().unwrap();
    assert!(tuning.certificate.compatible);
    let mut candidates = LabProtocol::paper_candidates();
    candidates.push(Candidate::new("certified", tuning.config));
    let r = LabProtocol::paper()
        .run_all(&candidates, &[LabCase::A], &[1, 2, 3], 2)
        .unwrap();
    let (pi, ours) = (
        r.mean(r.candidate("PI").unwrap(), LabCase::A),
        r.mean(r.candidate("certified").unwrap(), LabCase::A),
    );
    assert!(
        ours.pmae < pi.pmae && ours.omega_rms < pi.omega_rms,
        "{ours:?} {pi:?}"
    );
    assert!(ours.v_rms > pi.v_rms, "{ours:?} {pi:?}");
}

/// The skid robot: its case-1 loads can be certified, its case-2 loads
/// (the paper ADRC's own estimates there) cannot, and the tuner says the
/// motors are why, as `docs/reproduction.md` reports.
#[test]
fn the_skid_robot_is_certified_for_case_1_only() {
    use adrc::sim::{request, skid_loads, IdentificationProtocol};
    use adrc::{Constraint, ErrorKind};
    let ident = IdentificationProtocol::skid();
    let ranges = ident.run(1).unwrap().ranges(3.0, 0.01, 0.0).unwrap();
    let [case1, case2] = skid_loads();
    let tuned = request(&ident, ranges, case1).tune().unwrap();
    assert!(tuned.certificate.compatible);
    let e = request(&ident, ranges, case2).tune().unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::Infeasible { constraint: Constraint::Motors, best, .. } if best > 1.0),
        "{e:?}"
    );
}
