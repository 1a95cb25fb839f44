//! End to end: the built `adrc` binary on the files of `tests/data`.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn adrc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_adrc"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn generated_log() {
    let made = common::robot_log();
    let path = data("robot_log.csv");
    if std::env::var_os("ADRC_WRITE_DATA").is_some() {
        std::fs::write(&path, &made).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap();
    assert!(
        committed == made,
        "robot_log.csv is not what tests/common makes"
    );
}

/// The `[lo, hi]` after "interval" in `identify`'s report.
fn interval(report: &str) -> (f64, f64) {
    let at = report.find("interval [").expect("an interval") + "interval [".len();
    let rest = &report[at..];
    let inner = &rest[..rest.find(']').unwrap()];
    let (lo, hi) = inner.split_once(", ").unwrap();
    (lo.parse().unwrap(), hi.parse().unwrap())
}

#[test]
fn identify_recovers_the_simulated_inertias_within_their_intervals() {
    let log = data("robot_log.csv");
    let log = log.to_str().unwrap();
    for (input, output, channel, truth) in [
        ("force", "v", "linear", common::MASS),
        ("torque", "w", "angular", common::YAW),
    ] {
        let out = adrc(&[
            "identify",
            log,
            "--input",
            input,
            "--output",
            output,
            "--channel",
            channel,
        ]);
        let report = text(&out.stdout);
        assert!(out.status.success(), "{report}{}", text(&out.stderr));
        let (lo, hi) = interval(&report);
        assert!(
            lo < truth && truth < hi,
            "{truth} not in [{lo}, {hi}]:\n{report}"
        );
        // narrow enough to tune with: a few tenths of a percent
        assert!(hi / lo < 1.01, "{report}");
        assert!(report.contains("uniform"), "{report}");
    }
}

#[test]
fn identify_writes_a_channel_of_a_tuning_request() {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Part {
        linear: adrc::ChannelRequest<f64>,
    }
    let log = data("robot_log.csv");
    let out = adrc(&[
        "identify",
        log.to_str().unwrap(),
        "--input",
        "force",
        "--output",
        "v",
        "--toml",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // the report moves to stderr, the TOML alone is on stdout
    let (lo, hi) = interval(&text(&out.stderr));
    let part: Part = toml::from_str(&text(&out.stdout)).expect("a channel request");
    let range = part.linear.inertia;
    assert!(
        range.min <= lo && hi <= range.max,
        "{:?} vs [{lo}, {hi}]",
        range
    );
    assert!(range.min < common::MASS && common::MASS < range.max);

    // pasted into a request in place of its linear channel, it tunes
    let request = std::fs::read_to_string(data("request.toml")).unwrap();
    let mut request: toml::Table = toml::from_str(&request).unwrap();
    let part: toml::Table = toml::from_str(&text(&out.stdout)).unwrap();
    request.insert("linear".into(), part["linear"].clone());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("request.toml");
    std::fs::write(&path, toml::to_string(&request).unwrap()).unwrap();
    let tuned = adrc(&["tune", path.to_str().unwrap()]);
    assert!(tuned.status.success(), "{}", text(&tuned.stderr));
}

/// A copy of the log with `edit` applied to its lines (the header is line 1).
fn edited_log(dir: &Path, name: &str, edit: impl Fn(usize, &str) -> Option<String>) -> PathBuf {
    let log = std::fs::read_to_string(data("robot_log.csv")).unwrap();
    let lines: Vec<String> = log
        .lines()
        .enumerate()
        .filter_map(|(i, l)| edit(i + 1, l))
        .collect();
    let path = dir.join(name);
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    path
}

fn identify_error(path: &Path) -> (i32, String) {
    let out = adrc(&[
        "identify",
        path.to_str().unwrap(),
        "--input",
        "force",
        "--output",
        "v",
    ]);
    (out.status.code().unwrap(), text(&out.stderr))
}

#[test]
fn bad_logs_are_refused_naming_the_row_or_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let short = edited_log(d, "short.csv", |i, l| (i <= 41).then(|| l.into()));
    let (code, e) = identify_error(&short);
    assert_eq!(code, 1);
    assert!(e.contains("40 samples: too short"), "{e}");

    // line 100's force cell is text
    let text_cell = edited_log(d, "text.csv", |i, l| {
        Some(if i == 100 {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells[5] = "n/a";
            cells.join(",")
        } else {
            l.into()
        })
    });
    let (code, e) = identify_error(&text_cell);
    assert_eq!(code, 1);
    assert!(e.contains("line 100, column `force`: `n/a`"), "{e}");

    // five rows lost after line 199
    let gap = edited_log(d, "gap.csv", |i, l| {
        (!(200..205).contains(&i)).then(|| l.into())
    });
    let (code, e) = identify_error(&gap);
    assert_eq!(code, 1);
    assert!(e.contains("line 200: a gap in time"), "{e}");

    // a constant force excites nothing
    let flat = edited_log(d, "flat.csv", |i, l| {
        Some(if i == 1 {
            l.into()
        } else {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells[5] = "5.0";
            cells.join(",")
        })
    });
    let (code, e) = identify_error(&flat);
    assert_eq!(code, 1);
    assert!(e.contains("the input column `force`"), "{e}");
    assert!(e.contains("constant"), "{e}");

    // a column that is not there is a usage error
    let out = adrc(&[
        "identify",
        data("robot_log.csv").to_str().unwrap(),
        "--input",
        "thrust",
        "--output",
        "v",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("no column `thrust`"));
}

#[test]
fn identify_reports_a_time_column_that_is_not_uniform() {
    let dir = tempfile::tempdir().unwrap();
    // every other sample logged 3 ms late
    let jitter = edited_log(dir.path(), "jitter.csv", |i, l| {
        Some(if i > 1 && i % 2 == 0 {
            let (t, rest) = l.split_once(',').unwrap();
            format!("{},{rest}", t.parse::<f64>().unwrap() + 0.003)
        } else {
            l.into()
        })
    });
    let out = adrc(&[
        "identify",
        jitter.to_str().unwrap(),
        "--input",
        "force",
        "--output",
        "v",
    ]);
    assert!(out.status.success());
    assert!(
        text(&out.stdout).contains("NOT uniform"),
        "{}",
        text(&out.stdout)
    );
}

/// The guarantee's lines: from "For every" up to the first line that is
/// neither indented nor part of the opening sentence.
fn guarantee(s: &str) -> String {
    let start = s.find("For ").expect("a guarantee");
    let end = s[start..]
        .find("The initial errors may be")
        .map(|i| {
            let from = start + i;
            from + s[from..].find('\n').unwrap() + 1
        })
        .expect("the guarantee's last line");
    s[start..end].to_string()
}

#[test]
fn tune_then_check_prints_the_same_guarantee() {
    let dir = tempfile::tempdir().unwrap();
    let request = data("request.toml");
    let request = request.to_str().unwrap();
    let tuned = adrc(&["tune", request]);
    assert!(tuned.status.success(), "{}", text(&tuned.stderr));
    let config = dir.path().join("config.toml");
    std::fs::write(&config, &tuned.stdout).unwrap();
    let said = guarantee(&text(&tuned.stderr));
    assert!(said.contains("the motors never saturate"), "{said}");

    // with the request as the load, and with a load file of the same loads
    for load in [request, data("load.toml").to_str().unwrap()] {
        let checked = adrc(&["check", config.to_str().unwrap(), "--load", load]);
        let stdout = text(&checked.stdout);
        assert!(
            checked.status.success(),
            "{stdout}{}",
            text(&checked.stderr)
        );
        assert!(stdout.contains("valid"), "{stdout}");
        assert!(stdout.contains("stable for every constant true inertia"));
        assert_eq!(guarantee(&stdout), said);
    }

    // the same configuration as JSON reads the same
    let value: toml::Value = toml::from_str(&text(&tuned.stdout)).unwrap();
    let json = dir.path().join("config.json");
    std::fs::write(&json, serde_json::to_string_pretty(&value).unwrap()).unwrap();
    let checked = adrc(&["check", json.to_str().unwrap(), "--load", request]);
    assert!(checked.status.success(), "{}", text(&checked.stderr));
    assert_eq!(guarantee(&text(&checked.stdout)), said);
}

#[test]
fn check_fails_a_load_the_motors_cannot_carry() {
    let out = adrc(&[
        "check",
        data("tuned.toml").to_str().unwrap(),
        "--load",
        data("heavy_load.toml").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stdout).contains("NOT certified"),
        "{}",
        text(&out.stdout)
    );
}

#[test]
fn misspelled_and_out_of_range_fields_are_refused_with_their_full_path() {
    let path = "`angular.observer.bandwidth.";
    for (file, says) in [
        ("misspelled.toml", "omega_oo`"),
        ("misspelled.json", "omgea_o`"),
        // below the library's range: its refusal, located in the file
        (
            "out_of_range.toml",
            "omega_o`: angular channel: `omega_o` must be strictly positive",
        ),
        (
            "out_of_range.json",
            "omega_o`: angular channel: `omega_o` must be strictly positive",
        ),
        // beyond the float's range: the parser's refusal
        ("overflow.toml", "omega_o` (line 12)"),
        ("overflow.json", "omega_o` (line 6): number out of range"),
    ] {
        let out = adrc(&["check", data(file).to_str().unwrap()]);
        let e = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{file}: {e}");
        assert!(e.contains(&format!("{path}{says}")), "{file}: {e}");
    }
    // and the unbroken file passes
    let out = adrc(&["check", data("robot.json").to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
}

#[test]
fn an_infeasible_request_exits_1_naming_the_constraint() {
    let dir = tempfile::tempdir().unwrap();
    let request = std::fs::read_to_string(data("request.toml")).unwrap();
    // motors of 1 N·m cannot carry 60 N of drag on 0.12 m sprockets
    let weak = request.replace("torque_limit = 12.0", "torque_limit = 1.0");
    let path = dir.path().join("weak.toml");
    std::fs::write(&path, weak).unwrap();
    let out = adrc(&["tune", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("the motors"),
        "{}",
        text(&out.stderr)
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn simulate_writes_every_term_and_a_plot() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let svg = dir.path().join("run.svg");
    let out = adrc(&[
        "simulate",
        data("robot.toml").to_str().unwrap(),
        "--mass",
        "60",
        "--yaw",
        "3.4",
        "--csv",
        csv.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let rows = std::fs::read_to_string(&csv).unwrap();
    let mut lines = rows.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    // one row per period of the 6 s run at 50 Hz
    assert_eq!(lines.clone().count(), 300);
    for term in [
        "time",
        "plant.linear",
        "tracks.left",
        "tracks.right_saturated",
        "linear.disturbance",
        "linear.integral_state",
        "angular.applied",
        "angular.faults.measurement",
        "conditioning.linear_stopped",
    ] {
        assert!(header.contains(&term), "{term} not in {header:?}");
    }
    // the loop settles on the speed after the drag steps on
    let last: Vec<f64> = lines
        .last()
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    let at = |name: &str| last[header.iter().position(|h| *h == name).unwrap()];
    assert!(
        (at("plant.linear") - 0.5).abs() < 0.01,
        "{}",
        at("plant.linear")
    );
    assert!(at("plant.force_disturbance") < 0.0);
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.contains("<svg") && plot.contains("track torques"));
}

#[test]
fn simulate_runs_the_tracked_vehicle_too() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("tracked.csv");
    let out = adrc(&[
        "simulate",
        data("robot.toml").to_str().unwrap(),
        "--plant",
        "tracked",
        "--resistance",
        "0.08",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let rows = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let last: Vec<f64> = rows
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    // the resistance under the right track is on, and the loops hold both
    // velocities against it, the observers reporting it as disturbance
    assert!(last[col("plant.right_resistance")] > 0.0);
    assert!((last[col("plant.linear")] - 0.5).abs() < 0.01);
    assert!((last[col("plant.angular")] - 0.5).abs() < 0.01);
    assert!(last[col("linear.disturbance")] < 0.0);
}

#[test]
fn every_subcommand_has_help_with_the_exit_codes() {
    for sub in [&[][..], &["identify"], &["tune"], &["check"], &["simulate"]] {
        let args: Vec<&str> = sub.iter().copied().chain(["--help"]).collect();
        let out = adrc(&args);
        assert!(out.status.success());
        let help = text(&out.stdout);
        assert!(
            help.contains("Exit codes:") && help.contains("2  usage"),
            "{help}"
        );
    }
}

#[test]
fn usage_and_io_errors_exit_2() {
    let out = adrc(&["check", "no/such/file.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("cannot read"));
    let out = adrc(&["identify"]);
    assert_eq!(out.status.code(), Some(2));
    let out = adrc(&["tune", "--no-such-flag"]);
    assert_eq!(out.status.code(), Some(2));
    // a delay in samples where seconds are asked
    let (config, dir) = (data("tuned.toml"), tempfile::tempdir().unwrap());
    let csv = dir.path().join("run.csv");
    let out = adrc(&[
        "simulate",
        config.to_str().unwrap(),
        "--delay",
        "2",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("in seconds"),
        "{}",
        text(&out.stderr)
    );
}

/// A request that declares its actuator path is tuned for it, and `check`
/// certifies the configuration with it, its margins beyond the declared
/// delay and lag.
#[test]
fn a_declared_actuator_is_tuned_and_checked() {
    let dir = tempfile::tempdir().unwrap();
    let request = dir.path().join("request.toml");
    let base = std::fs::read_to_string(data("request.toml")).unwrap();
    std::fs::write(
        &request,
        format!("actuator = {{ delay = 1, lag = 0.015 }}\n{base}"),
    )
    .unwrap();
    let request = request.to_str().unwrap();
    let tuned = adrc(&["tune", request]);
    assert!(tuned.status.success(), "{}", text(&tuned.stderr));
    let out = text(&tuned.stdout);
    assert!(
        out.contains("[angular.actuator]") && out.contains("lag = 0.015"),
        "{out}"
    );
    let config = dir.path().join("config.toml");
    std::fs::write(&config, &tuned.stdout).unwrap();
    let checked = adrc(&["check", config.to_str().unwrap(), "--load", request]);
    let stdout = text(&checked.stdout);
    assert!(
        checked.status.success(),
        "{stdout}{}",
        text(&checked.stderr)
    );
    assert!(
        stdout.contains("margins beyond the declared 1 sample of delay and 15.0 ms of lag"),
        "{stdout}"
    );
    assert_eq!(guarantee(&stdout), guarantee(&text(&tuned.stderr)));
}
