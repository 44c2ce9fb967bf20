//! The built binary and what it prints.

use std::process::{Command, Output};

/// The path of the built `vskye-viz` binary (the one place tests name it).
pub const BIN: &str = env!("CARGO_BIN_EXE_vskye-viz");

pub fn bin() -> Command {
    Command::new(BIN)
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Asserts the run succeeded (showing its stderr if not); its stdout.
pub fn ok(out: &Output) -> String {
    assert!(out.status.success(), "{:?}: {}", out.status, stderr(out));
    stdout(out)
}

/// Runs `cmd` to the end; its stdout, asserting it succeeded.
pub fn run_ok(cmd: &mut Command) -> String {
    ok(&cmd.output().expect("running the command"))
}

/// Runs `cmd --csv CSV` to the end, asserting it succeeded; its stdout and
/// the CSV it wrote.
pub fn with_csv(mut cmd: Command, csv: &std::path::Path) -> (String, super::csv::Csv) {
    let out = run_ok(cmd.arg("--csv").arg(csv));
    (out, super::csv::Csv::read(csv))
}
