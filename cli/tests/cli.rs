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
