//! The Rerun logger as a user meets it: recordings saved with `--save` are
//! read back by the real Rerun reader (Python `rerun-sdk==0.36.3`,
//! `rerun.experimental.RrdReader`, through tests/helpers/rrd_summary.py) and
//! compared with the CSV of the same run; every way a run can end leaves a
//! complete file; viewers that cannot be reached are clear errors.
//!
//! The read-back tests skip (with a message) when the Python reader is not
//! installed, unless `VSKYE_REQUIRE_RERUN=1` (CI), which makes that a failure.
//! They need the `viz` feature (on by default).
#![cfg(feature = "viz")]

mod common;

use common::cli::{bin, stderr};
use common::csv::Csv;
use common::mission_path as mission;
use common::rrd::{
    assert_complete, events, reader_available, rerun_verify, rows, summary, Recording,
};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// CSV columns t, x, y, z.
fn csv_txyz(path: &Path) -> Vec<[f64; 4]> {
    Csv::read(path).floats(["t", "x", "y", "z"])
}

/// The pose rows of the recording equal the CSV positions, row by row.
fn assert_pose_matches_csv(s: &Value, csv: &Path) {
    let pose = s["pose"].as_array().unwrap();
    let rows = csv_txyz(csv);
    assert_eq!(pose.len(), rows.len(), "pose rows vs CSV rows");
    for (k, (p, r)) in pose.iter().zip(&rows).enumerate() {
        let t_ns = p[0].as_i64().unwrap();
        assert_eq!(t_ns, (r[0] * 1e9).round() as i64, "row {k}: time");
        for i in 0..3 {
            let (a, b) = (p[i + 1].as_f64().unwrap(), r[i + 1]);
            // Positions are single precision in the recording.
            assert!(
                (a - b).abs() <= 1e-6 * b.abs().max(1.0) + 1e-6,
                "row {k} axis {i}: rrd {a} vs csv {b}"
            );
        }
    }
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn saved_recording_reads_back_and_matches_the_csv() {
    if !reader_available("saved_recording_reads_back_and_matches_the_csv") {
        return;
    }
    let mut cmd = bin();
    cmd.arg(mission("vtol-steps.toml"))
        .args(["--duration", "12", "-q"]);
    let rec = Recording::run(cmd, true).ok();
    let s = rec.verified();
    let csv = rec.csv();

    // 12 s at the 50 Hz default log rate, both ends included.
    for e in [
        "/world/aircraft",
        "/world/aircraft/rotor_r/frame",
        "/world/aircraft/rotor_l/frame",
        "/world/aircraft/rotor_r/frame/thrust",
        "/plots/vtol/position",
        "/plots/vtol/altitude",
        "/plots/vtol/vz",
        "/plots/vtol/attitude",
        "/plots/vtol/heading",
        "/plots/actuators/throttle",
        "/plots/actuators/tilt",
        "/plots/aero/alpha_beta",
        "/plots/airspeed",
    ] {
        assert!(rows(&s, e) >= 601, "{e}: {} rows", rows(&s, e));
    }
    assert_eq!(rows(&s, "/world/aircraft"), 601);
    assert_eq!(rows(&s, "/plots/vtol/altitude"), 601);
    for e in [
        "/world",
        "/world/ground",
        "/world/takeoff",
        "/world/aircraft/model",
        "/world/aircraft/body_axes",
        "/world/aircraft/rotor_r/frame/model",
        "/world/aircraft/rotor_r/frame/disc",
        "/world/mission/waypoints",
        "/world/mission/planned_path",
        "/mission",
    ] {
        assert!(
            s["entities"][e]["static_rows"].as_u64().unwrap_or(0) >= 1,
            "static {e} missing"
        );
    }
    assert!(
        s["entities"]["/world/trajectory/vtol/0000"]["rows"]
            .as_u64()
            .unwrap()
            > 0
    );
    assert!(
        rows(&s, "/world/setpoint") >= 2,
        "the setpoint steps at t = 10 s"
    );
    assert!(s["entities"]["/world/aircraft/model"]["components"]
        .to_string()
        .contains("Asset3D:blob"));
    assert_pose_matches_csv(&s, &csv);
    // The altitude plot is h = -z.
    let csv = csv_txyz(&csv);
    for (a, r) in s["altitude"].as_array().unwrap().iter().zip(&csv) {
        assert!((a[1].as_f64().unwrap() + r[3]).abs() < 1e-3, "h vs -z");
    }
    let ev = events(&s);
    assert!(ev.iter().any(|e| e.contains("phase 0")), "{ev:?}");
    assert!(
        ev.last().unwrap().starts_with("run ended: timed_out"),
        "{ev:?}"
    );
    assert_eq!(s["modes"][0][1], "vtol");
}

#[test]
fn log_rate_decimates_samples_not_events() {
    if !reader_available("log_rate_decimates_samples_not_events") {
        return;
    }
    let mut cmd = bin();
    cmd.arg(mission("vtol-steps.toml"))
        .args(["--duration", "11", "--log-rate", "10", "-q"]);
    let rec = Recording::run(cmd, false).ok();
    let s = rec.complete();
    assert_eq!(rows(&s, "/world/aircraft"), 111, "11 s at 10 Hz, both ends");
    assert_eq!(rows(&s, "/plots/actuators/tilt"), 111);
    let pose = s["pose"].as_array().unwrap();
    for (k, p) in pose.iter().enumerate() {
        assert_eq!(
            p[0].as_i64().unwrap(),
            k as i64 * 100_000_000,
            "every 0.1 s"
        );
    }
    let ev = events(&s);
    assert!(ev.iter().any(|e| e.contains("duration cap")), "{ev:?}");

    // A rate above the control rate is refused.
    let out = bin()
        .arg(mission("vtol-steps.toml"))
        .args(["--log-rate", "100", "--save"])
        .arg(rec.rrd())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--log-rate"), "{}", stderr(&out));
}

#[test]
fn default_mission_is_flown_with_only_save() {
    if !reader_available("default_mission_is_flown_with_only_save") {
        return;
    }
    // No mission: the built-in one, as fast as possible (a file is the only output).
    let start = Instant::now();
    let mut cmd = bin();
    cmd.args(["--duration", "3"]);
    let rec = Recording::run(cmd, false).ok();
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "not paced in real time"
    );
    let err = rec.stderr();
    assert!(err.contains("recording:") && err.contains("f.rrd"), "{err}");
    let s = rec.complete();
    assert_eq!(rows(&s, "/world/aircraft"), 151);
}

/// Starts a paced run, waits for `after`, sends `signal`, returns the output.
fn interrupted(signal: &str, after: Duration, rrd: &Path, csv: &Path) -> Output {
    let child = bin()
        .arg(mission("takeoff.toml"))
        .args(["--speed", "10", "-q", "--save"])
        .arg(rrd)
        .arg("--csv")
        .arg(csv)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    // This one process, by its id.
    let st = Command::new("kill")
        .args(["-s", signal, "--"])
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(st.success());
    child.wait_with_output().unwrap()
}

fn check_interrupted(signal: &str) {
    let dir = tempdir();
    let (rrd, csv) = (dir.path().join("f.rrd"), dir.path().join("f.csv"));
    let out = interrupted(signal, Duration::from_millis(2500), &rrd, &csv);
    assert_eq!(out.status.code(), Some(0), "SIG{signal}: {}", stderr(&out));
    let s = summary(&rrd);
    assert_complete(&s);
    rerun_verify(&rrd);
    let ev = events(&s);
    assert!(
        ev.iter().any(|e| e.contains("stopped by the user")),
        "{ev:?}"
    );
    assert!(
        ev.last().unwrap().starts_with("run ended: stopped"),
        "{ev:?}"
    );
    let n = rows(&s, "/world/aircraft");
    assert!(n > 50, "only {n} rows before SIG{signal}");
    // Nothing meant for the file was lost: every CSV row is in the recording.
    assert_pose_matches_csv(&s, &csv);
}

#[test]
fn sigint_mid_run_leaves_a_complete_file() {
    if reader_available("sigint_mid_run_leaves_a_complete_file") {
        check_interrupted("INT");
    }
}

#[test]
fn sigterm_mid_run_leaves_a_complete_file() {
    if reader_available("sigterm_mid_run_leaves_a_complete_file") {
        check_interrupted("TERM");
    }
}

#[test]
fn a_panic_mid_flight_leaves_a_complete_file() {
    if !reader_available("a_panic_mid_flight_leaves_a_complete_file") {
        return;
    }
    // The sink thread panics at t = 3 s (a testing hook).
    let mut cmd = bin();
    cmd.arg(mission("vtol-steps.toml"))
        .args(["--duration", "8", "-q", "--fault", "panic@3"]);
    let rec = Recording::run(cmd, true);
    assert_eq!(rec.out.status.code(), Some(1), "{}", rec.stderr());
    assert!(rec.stderr().contains("panicked"), "{}", rec.stderr());
    let s = rec.verified();
    assert_eq!(
        rows(&s, "/world/aircraft"),
        151,
        "every sample up to the panic at 3 s"
    );
    assert_pose_matches_csv(&s, &rec.csv());
}

#[test]
fn an_error_mid_flight_keeps_the_recording_going() {
    if !reader_available("an_error_mid_flight_keeps_the_recording_going") {
        return;
    }
    // Another sink fails at t = 2 s; the recording is unaffected.
    let mut cmd = bin();
    cmd.arg(mission("vtol-steps.toml"))
        .args(["--duration", "5", "-q", "--fault", "error@2"]);
    let rec = Recording::run(cmd, false);
    assert_eq!(
        rec.out.status.code(),
        Some(1),
        "a failed sink is reported: {}",
        rec.stderr()
    );
    assert!(rec.stderr().contains("injected error"), "{}", rec.stderr());
    let s = rec.complete();
    assert_eq!(rows(&s, "/world/aircraft"), 251);
}

#[test]
fn a_crash_ends_the_recording_cleanly() {
    if !reader_available("a_crash_ends_the_recording_cleanly") {
        return;
    }
    let dir = tempdir();
    let m = dir.path().join("drop.toml");
    std::fs::write(
        &m,
        r#"name = "drop"
description = "Rotors off at 20 m: it falls and crashes."
duration = 20.0
[initial]
position_ned = [0.0, 0.0, -20.0]
velocity_body = [0.0, 0.0, 0.0]
quaternion = [0.70710678, 0.0, -0.70710678, 0.0]
rates_body = [0.0, 0.0, 0.0]
[[actuators]]
t = 0.0
delta_r = 0.0
delta_l = 0.0
lambda_r = 0.0
lambda_l = 0.0
"#,
    )
    .unwrap();
    let json = dir.path().join("f.json");
    let mut cmd = bin();
    cmd.arg(&m).arg("-q").arg("--report").arg(&json);
    let s = Recording::run(cmd, false).ok().complete();
    let report: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["outcome"], "crashed");
    let ev = events(&s);
    assert!(ev.iter().any(|e| e.starts_with("CRASH")), "{ev:?}");
    assert!(
        ev.last().unwrap().starts_with("run ended: crashed"),
        "{ev:?}"
    );
    let modes: Vec<&str> = s["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m[1].as_str().unwrap())
        .collect();
    assert_eq!(modes, ["open_loop", "crashed"]);
    // The last pose is on the ground.
    let last = s["pose"].as_array().unwrap().last().unwrap().clone();
    assert!(last[3].as_f64().unwrap().abs() < 0.05, "last pose {last}");
    assert!(s["entities"]
        .as_object()
        .unwrap()
        .keys()
        .any(|k| k.starts_with("/world/trajectory/crashed/")));
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[test]
fn an_unreachable_viewer_is_a_clear_error() {
    let port = free_port(); // closed again: nobody listens there
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let start = Instant::now();
    let mut cmd = bin();
    cmd.arg(mission("vtol-steps.toml"))
        .args(["--duration", "1", "--connect", &url]);
    let rec = Recording::run(cmd, false);
    let out = &rec.out;
    assert!(
        !rec.rrd().exists(),
        "no recording is started when the viewer cannot be reached"
    );
    assert!(start.elapsed() < Duration::from_secs(20));
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(out);
    assert!(
        err.contains("cannot reach a Rerun viewer") && err.contains(&url),
        "{err}"
    );
    assert!(err.contains("pip install rerun-sdk==0.36.3"), "{err}");
    // A bad URL is refused too.
    let out = bin()
        .args(["--duration", "1", "--connect", "http://nowhere"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("not a Rerun gRPC URL"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn no_viewer_on_path_is_a_clear_error() {
    let empty = tempdir();
    // --spawn without `rerun` on PATH.
    let out = bin()
        .env("PATH", empty.path())
        .args(["--duration", "1", "--spawn"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("--spawn") && err.contains("pip install rerun-sdk==0.36.3"),
        "{err}"
    );
    // No output at all and no viewer to start: the outputs are listed.
    let out = bin()
        .env("PATH", empty.path())
        .args(["--duration", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    for flag in [
        "--save",
        "--spawn",
        "--connect",
        "--serve",
        "--csv",
        "--report",
    ] {
        assert!(err.contains(flag), "{flag} not listed: {err}");
    }
}

/// The `rerun` executable itself: the `rerun` on PATH of a pip install is a
/// Python launcher that runs it as a child, so stopping the launcher would
/// leave the server running.
fn rerun_binary() -> Option<PathBuf> {
    let out = Command::new("python3")
        .args(["-c", "import os, rerun_cli; print(os.path.join(os.path.dirname(rerun_cli.__file__), 'rerun'))"])
        .output()
        .ok()?;
    let p = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    p.is_file().then_some(p)
}

/// A headless gRPC proxy (`rerun --serve-grpc`) standing in for a viewer.
struct Proxy(std::process::Child);

impl Proxy {
    /// `save`: the proxy also writes what it receives to this file.
    fn start(port: u16, save: Option<&Path>) -> Option<Self> {
        let mut cmd = Command::new(rerun_binary()?);
        cmd.args(["--serve-grpc", "--port", &port.to_string()]);
        if let Some(p) = save {
            cmd.arg("--save").arg(p);
        }
        let child = cmd
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        let proxy = Self(child);
        let start = Instant::now();
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            if start.elapsed() > Duration::from_secs(20) {
                return None;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        Some(proxy)
    }

    /// Stops this server (only it, by its process id).
    fn stop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }

    /// Asks it to finish (Ctrl-C), so that what it saved is flushed.
    fn interrupt(&mut self) {
        let _ = Command::new("kill")
            .args(["-s", "INT", "--"])
            .arg(self.0.id().to_string())
            .status();
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if self.0.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        self.stop();
    }
}

/// Waits until `path` has not changed size for 2 s (at least 3 s in all,
/// at most 30 s): a loaded machine can take seconds to write what arrived.
fn wait_until_settled(path: &Path) {
    let size = || std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    let start = Instant::now();
    let (mut last, mut since) = (size(), Instant::now());
    while start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(100));
        let now = size();
        if now != last {
            (last, since) = (now, Instant::now());
        } else if since.elapsed() >= Duration::from_secs(2)
            && start.elapsed() >= Duration::from_secs(3)
        {
            return;
        }
    }
}

impl Drop for Proxy {
    fn drop(&mut self) {
        self.stop();
    }
}

#[test]
fn a_viewer_going_away_mid_flight_leaves_the_file_complete() {
    if !reader_available("a_viewer_going_away_mid_flight_leaves_the_file_complete") {
        return;
    }
    let port = free_port();
    let Some(mut proxy) = Proxy::start(port, None) else {
        eprintln!(
            "SKIPPED: no `rerun` CLI to stand in for a viewer (pip install rerun-sdk==0.36.3)"
        );
        return;
    };
    let dir = tempdir();
    let rrd = dir.path().join("f.rrd");
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let child = bin()
        .arg(mission("vtol-steps.toml"))
        .args([
            "--duration",
            "30",
            "--speed",
            "10",
            "--connect",
            &url,
            "--save",
        ])
        .arg(&rrd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1200));
    proxy.stop(); // the viewer goes away
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("went away"), "{}", stderr(&out));
    let s = summary(&rrd);
    assert_complete(&s);
    assert_eq!(
        rows(&s, "/world/aircraft"),
        1501,
        "the whole 30 s flight is in the file"
    );
}

#[test]
fn a_live_viewer_gets_every_sample_at_8x() {
    if !reader_available("a_live_viewer_gets_every_sample_at_8x") {
        return;
    }
    let port = free_port();
    let dir = tempdir();
    let received = dir.path().join("received.rrd");
    let Some(mut proxy) = Proxy::start(port, Some(&received)) else {
        eprintln!(
            "SKIPPED: no `rerun` CLI to stand in for a viewer (pip install rerun-sdk==0.36.3)"
        );
        return;
    };
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    // Only a viewer: the lossy path, where any drop is counted and reported.
    let out = bin()
        .arg(mission("vtol-steps.toml"))
        .args(["--duration", "12", "--speed", "8", "--connect", &url])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("live viewer: 0 samples dropped before logging, 0 chunks (0 rows) dropped"),
        "{err}"
    );
    // The stand-in viewer writes what it received after the sender has
    // gone: give it time on a loaded machine (500 ms once left 15 rows out).
    wait_until_settled(&received);
    proxy.interrupt();
    let s = summary(&received);
    assert_eq!(
        rows(&s, "/world/aircraft"),
        601,
        "every sample reached the viewer"
    );
    assert_eq!(rows(&s, "/plots/actuators/tilt"), 601);
    assert!(
        s["blueprints"].as_u64().unwrap() >= 1,
        "the layout is sent to the viewer"
    );
}

/// Flying on sensors, the recording holds the estimated pose (a second,
/// translucent aircraft), the true-vs-estimated and raw-sensor plots and
/// the GNSS fixes as 3D points; without sensors none of them.
#[test]
fn sensors_are_recorded() {
    if !reader_available("sensors_are_recorded") {
        return;
    }
    let [on, off] = ["paper-sensors.toml", "paper.toml"].map(|m| {
        let mut cmd = bin();
        cmd.arg(mission(m))
            .args(["--fast", "--quiet", "--duration", "20"]);
        Recording::run(cmd, false).ok()
    });
    let s = on.complete();
    // Aligned from the second step on: 1001 samples, one before alignment.
    assert_eq!(rows(&s, "/world/aircraft"), 1001);
    assert_eq!(rows(&s, "/world/estimate"), 1000);
    assert_eq!(s["entities"]["/world/estimate/model"]["static_rows"], 1);
    for p in [
        "/plots/estimate/attitude_vertical",
        "/plots/estimate/attitude_euler",
        "/plots/estimate/altitude",
        "/plots/estimate/position",
        "/plots/estimate/airspeed",
        "/plots/sensors/gyro",
        "/plots/sensors/accel",
    ] {
        assert_eq!(rows(&s, p), 1001, "{p}");
    }
    // 5 Hz fixes, delivered 0.12 s after their time of validity: 100 in 20 s.
    let fixes: u64 = s["entities"]
        .as_object()
        .unwrap()
        .iter()
        .filter(|(k, _)| k.starts_with("/world/sensors/gnss/"))
        .map(|(_, v)| v["rows"].as_u64().unwrap())
        .sum();
    assert!((99..=100).contains(&fixes), "{fixes} GNSS fixes");
    let s = summary(&off.rrd());
    let ents = s["entities"].as_object().unwrap();
    assert!(!ents
        .keys()
        .any(|k| k.starts_with("/world/estimate") || k.starts_with("/world/sensors")));
}

/// Flying on sensors, the estimate's vertical Euler plot is gated like the
/// VTOL loops: values while hovering, none in fixed-wing flight (at most
/// the one empty row that breaks the line); its 3-2-1 plot is not gated.
#[test]
fn the_estimated_vertical_euler_angles_are_plotted_while_rotor_borne() {
    if !reader_available("the_estimated_vertical_euler_angles_are_plotted_while_rotor_borne") {
        return;
    }
    let dir = tempdir();
    let (toml, rrd) = (dir.path().join("m.toml"), dir.path().join("m.rrd"));
    std::fs::write(
        &toml,
        r#"
[sensors]
enabled = true
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -100.0]
[[phases]]
kind = "vtol"
waypoints = [{ position_ned = [0.0, 0.0, -100.0], hold_s = 5.0 }]
[[phases]]
kind = "transition"
toward_ned = [300.0, 0.0, -100.0]
[[phases]]
kind = "fixed_wing"
waypoints = [{ position_ned = [600.0, 0.0, -100.0] }]
"#,
    )
    .unwrap();
    let out = bin()
        .arg(&toml)
        .args(["--fast", "--quiet", "--duration", "25", "--save"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let s = summary(&rrd);
    assert_complete(&s);
    let modes = mode_intervals(&s);
    for p in vskye_logger::ROTOR_BORNE_ESTIMATE_PLOTS {
        let p = format!("/{p}");
        // Every hover row but the first, before the estimator has aligned.
        let (hover, hover_values) = rows_in_mode(&s, &p, &modes, "vtol");
        assert!(
            hover > 200 && hover_values + 1 >= hover,
            "{p}: {hover_values} of {hover} in hover"
        );
        let (fw, fw_values) = rows_in_mode(&s, &p, &modes, "fixed_wing");
        assert_eq!(fw_values, 0, "{p}: {fw_values} values in fixed-wing flight");
        assert!(fw <= 1, "{p}: {fw} rows in fixed-wing flight");
    }
    let (fw, fw_values) = rows_in_mode(&s, "/plots/estimate/attitude_euler", &modes, "fixed_wing");
    assert!(fw > 500 && fw_values == fw, "{fw_values} of {fw}");
}

/// Time intervals of the mode lane: [(start_ns, end_ns, mode)].
fn mode_intervals(s: &Value) -> Vec<(i64, i64, String)> {
    let modes: Vec<(i64, String)> = s["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| (m[0].as_i64().unwrap(), m[1].as_str().unwrap().to_string()))
        .collect();
    modes
        .iter()
        .enumerate()
        .map(|(i, (t, m))| {
            let end = modes.get(i + 1).map_or(i64::MAX, |n| n.0);
            (*t, end, m.clone())
        })
        .filter(|(t, end, _)| end > t)
        .collect()
}

/// (rows, rows with values) of a plot inside the intervals of `mode`.
fn rows_in_mode(s: &Value, plot: &str, modes: &[(i64, i64, String)], mode: &str) -> (usize, usize) {
    let rows = s["plot_rows"][plot]
        .as_array()
        .unwrap_or_else(|| panic!("no rows of {plot}"));
    let inside: Vec<u64> = rows
        .iter()
        .filter(|r| {
            let t = r[0].as_i64().unwrap();
            modes.iter().any(|(a, b, m)| m == mode && *a <= t && t < *b)
        })
        .map(|r| r[1].as_u64().unwrap())
        .collect();
    (inside.len(), inside.iter().filter(|n| **n > 0).count())
}

#[test]
fn the_default_mission_plots_each_loop_in_its_mode_and_records_the_corridor() {
    if !reader_available("the_default_mission_plots_each_loop_in_its_mode_and_records_the_corridor")
    {
        return;
    }
    let mut cmd = bin();
    cmd.arg("-q");
    let s = Recording::run(cmd, false).ok().complete();
    let modes = mode_intervals(&s);
    for m in ["vtol", "transition", "fixed_wing"] {
        assert!(modes.iter().any(|i| i.2 == m), "no {m} in {modes:?}");
    }
    // The VTOL cascade's plots (vertical Euler angles, position, heading):
    // values all through the hover, none in fixed-wing flight (at most the
    // one empty row that breaks the line).
    for p in vskye_logger::ROTOR_BORNE_PLOTS {
        let p = format!("/{p}");
        let (hover, hover_values) = rows_in_mode(&s, &p, &modes, "vtol");
        assert!(
            hover > 1000 && hover_values == hover,
            "{p}: {hover_values} of {hover} in hover"
        );
        let (fw, fw_values) = rows_in_mode(&s, &p, &modes, "fixed_wing");
        assert_eq!(fw_values, 0, "{p}: {fw_values} values in fixed-wing flight");
        assert!(fw <= 1, "{p}: {fw} rows in fixed-wing flight");
    }
    // The fixed-wing attitude plots: the other way round.
    for p in vskye_logger::WING_BORNE_PLOTS {
        let p = format!("/{p}");
        let (hover, hover_values) = rows_in_mode(&s, &p, &modes, "vtol");
        assert_eq!(hover_values, 0, "{p}: {hover_values} values in hover");
        assert!(hover <= 1, "{p}: {hover} rows in hover");
        let (fw, fw_values) = rows_in_mode(&s, &p, &modes, "fixed_wing");
        assert!(
            fw > 1000 && fw_values == fw,
            "{p}: {fw_values} of {fw} in fixed wing"
        );
    }
    // Plots valid in every mode stay continuous.
    let n = rows(&s, "/world/aircraft");
    for p in [
        "/plots/vtol/altitude",
        "/plots/airspeed",
        "/plots/aero/alpha_beta",
    ] {
        assert_eq!(rows(&s, p), n, "{p}");
    }

    // The corridor: cells on both branches, the trim line, the stall lines.
    let c = &s["corridor"];
    let count = |p: &str, k: &str| c[p][k].as_u64().unwrap_or(0);
    assert!(
        count("/plots/transition/corridor/pulling", "positions") > 100,
        "{c}"
    );
    assert!(
        count("/plots/transition/corridor/pushing", "positions") > 100,
        "{c}"
    );
    assert!(count("/plots/transition/trim", "strips") > 20, "{c}");
    assert_eq!(count("/plots/transition/stall", "strips"), 3, "{c}");
    // Its trim points are the library's corridor, in chart coordinates.
    let cols = vskye_core::trim::default_corridor(&vskye_core::params::Airframe::default());
    let lib: Vec<[f32; 2]> = cols
        .iter()
        .flat_map(|col| &col.trims)
        .map(|t| vskye_logger::chart_xy(t.airspeed_m_s, t.pitch_rad))
        .collect();
    let rec: Vec<[f64; 2]> = c["trim_points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect();
    assert_eq!(rec.len(), lib.len());
    for (r, l) in rec.iter().zip(&lib) {
        assert!(
            (r[0] - l[0] as f64).abs() < 1e-4 && (r[1] - l[1] as f64).abs() < 1e-4,
            "{r:?} vs {l:?}"
        );
    }
    // The flown transition is drawn on it while the mode is `transition`.
    let flown = s["flown"]["/plots/transition/flown/0"]
        .as_array()
        .expect("the flown transition");
    let (t0, t1, _) = modes.iter().find(|m| m.2 == "transition").unwrap();
    for r in flown {
        let t = r[0].as_i64().unwrap();
        assert!(
            *t0 <= t && t < *t1,
            "a path row at {t} ns outside the transition"
        );
    }
    assert!(
        flown.last().unwrap()[1].as_u64().unwrap() >= 20,
        "{flown:?}"
    );
}

/// Built with `--no-default-features --features viz`: no web viewer.
#[cfg(not(feature = "serve"))]
#[test]
fn serve_without_the_serve_feature_is_a_clear_error() {
    let out = bin().args(["--duration", "1", "--serve"]).output().unwrap();
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("--serve") && err.contains("`serve` feature"),
        "{err}"
    );
}

/// The air in the recording: the wind arrow at the aircraft and the wind
/// plot carry the CSV's wind columns row by row, and the mission text names
/// the turbulence.
#[test]
fn turbulent_recording_has_the_wind_arrow_plot_and_level() {
    if !reader_available("turbulent_recording_has_the_wind_arrow_plot_and_level") {
        return;
    }
    let mut cmd = bin();
    cmd.arg(mission("paper-turbulent.toml"))
        .args(["--duration", "6", "-q"]);
    let rec = Recording::run(cmd, true).ok();
    let s = rec.complete();
    assert_eq!(rows(&s, "/world/wind"), 301);
    assert_eq!(rows(&s, "/plots/aero/wind"), 301);
    assert!(s["entities"]["/world/wind"]["static_rows"].as_u64() >= Some(1));

    let rows = Csv::read(&rec.csv()).floats(["t", "x", "y", "z", "wind_n", "wind_e", "wind_d"]);
    let (plot, arrow) = (
        s["wind_plot"].as_array().unwrap(),
        s["wind_arrow"].as_array().unwrap(),
    );
    assert_eq!((plot.len(), arrow.len()), (rows.len(), rows.len()));
    // Single precision in the recording; the arrow is 0.5 m per m/s, from the CG.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs().max(1.0);
    let mut strongest = 0.0f64;
    for (k, r) in rows.iter().enumerate() {
        let t_ns = (r[0] * 1e9).round() as i64;
        assert_eq!(plot[k][0].as_i64().unwrap(), t_ns, "row {k}");
        assert_eq!(arrow[k][0].as_i64().unwrap(), t_ns, "row {k}");
        for i in 0..3 {
            let w = r[4 + i];
            assert!(
                close(plot[k][1 + i].as_f64().unwrap(), w),
                "row {k} plot {i}"
            );
            assert!(
                close(arrow[k][1 + i].as_f64().unwrap(), 0.5 * w),
                "row {k} arrow {i}"
            );
            assert!(
                close(arrow[k][4 + i].as_f64().unwrap(), r[1 + i]),
                "row {k} origin {i}"
            );
        }
        strongest = strongest.max(r[4].hypot(r[5] - 1.5));
    }
    // Moderate turbulence: the air departs from the 1.5 m/s mean by metres per second.
    assert!(strongest > 1.0, "{strongest}");
    let doc = s["mission_text"].as_str().unwrap();
    assert!(
        doc.contains("moderate Dryden turbulence") && doc.contains("W20 = 15.4 m/s"),
        "{doc}"
    );
    assert!(doc.contains("wind arrow"), "{doc}");
}

/// The rows of one entity (tests/helpers/rrd_scalars.py): `[t_ns, values]`.
fn entity_rows(rrd: &Path, entity: &str) -> Vec<(i64, Vec<Value>)> {
    let out = Command::new("python3")
        .arg(common::repo().join("tests/helpers/rrd_scalars.py"))
        .arg(rrd)
        .arg(entity)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let rows: Vec<Value> = serde_json::from_slice(&out.stdout).unwrap();
    rows.iter()
        .map(|r| (r[0].as_i64().unwrap(), r[1].as_array().unwrap().clone()))
        .collect()
}

/// Flying on sensors, the autopilot's wind estimate is plotted against the
/// true wind per axis and the rangefinder against the true distance along
/// x_B, only while they are given (`Sensed::wind_ned_est`, `range_m`;
/// hand-set here on a real flight's samples from 2 s to 4 s): no row
/// before, one empty row (a break in the line) at 4 s, none after.
#[test]
fn the_wind_estimate_and_the_range_are_plotted_only_while_given() {
    use vskye_core::run::Sink as _;
    if !reader_available("the_wind_estimate_and_the_range_are_plotted_only_while_given") {
        return;
    }
    // The wind laws off: no wind estimate of the autopilot's own; 20 m is
    // out of the rangefinder's reach. Only the values set here are given.
    let text = r#"
duration = 6.0
[sensors]
enabled = true
[controller.wind]
enabled = false
[wind]
velocity_ned = [3.0, -1.0, 0.0]
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -20.0]
[[phases]]
kind = "setpoints"
duration_s = 6.0
steps = [{ t_s = 0.0, position_ned = [0.0, 0.0, -20.0] }]
"#;
    let m = vskye_core::mission::Mission::from_toml(text, "given.toml", None).unwrap();
    let mut sim = vskye_core::sim::Simulation::new(m.clone()).unwrap();
    let dir = tempdir();
    let rrd = dir.path().join("given.rrd");
    let cfg = vskye_logger::RerunConfig {
        save: Some(rrd.clone()),
        live: Vec::new(),
        log_rate_hz: 50.0,
        quiet: true,
        notice: |_| {},
        live_plot_window_s: None,
    };
    let mut sink = vskye_logger::open(&cfg, &m).unwrap().sink;
    // The estimate 0.5 m/s north of the truth, the reading 0.2 m long.
    let mut heights = Vec::new();
    while !sim.finished() {
        let mut out = sim.step();
        let s = &mut out.sample;
        let given = (2.0 - 1e-9..4.0 - 1e-9).contains(&s.t);
        let wind = s.wind.total_ned();
        let h = -s.state.p_ned.z;
        // x_B's cosine with straight down: the range is h over it.
        let down = (s.state.attitude() * nalgebra::Vector3::x()).z;
        let e = s.sensed.as_deref_mut().expect("sensors on");
        if given {
            e.wind_ned_est = Some(wind + nalgebra::Vector3::new(0.5, 0.0, 0.0));
            e.range_m = Some(h + 0.2);
            heights.push((h, down));
        }
        sink.sample(&out).unwrap();
    }
    let report = sim.report(0.0);
    sink.finish(&report, 0).unwrap();
    drop(sink);
    assert_eq!(heights.len(), 100);
    let (from, to) = (2_000_000_000, 4_000_000_000);
    let wind = entity_rows(&rrd, "/plots/estimate/wind");
    let range = entity_rows(&rrd, "/plots/sensors/range");
    for (name, rows) in [("wind", &wind), ("range", &range)] {
        assert_eq!(rows.len(), 101, "{name}: 100 values and the break");
        assert_eq!(rows[0].0, from, "{name}: nothing before it is given");
        assert_eq!(rows[100], (to, vec![]), "{name}: the line breaks at 4 s");
        assert!(rows[..100].iter().all(|r| r.0 < to && !r.1.is_empty()));
    }
    let f = |v: &Value| v.as_f64().unwrap();
    for (k, (_, v)) in wind[..100].iter().enumerate() {
        assert_eq!(v.len(), 6, "true N E D, estimated N E D");
        // The constant 3, -1, 0 m/s wind; the estimate 0.5 m/s north of it.
        for (i, w) in [3.0, -1.0, 0.0].into_iter().enumerate() {
            assert!((f(&v[i]) - w).abs() < 1e-6, "row {k} axis {i}: {v:?}");
        }
        assert!((f(&v[3]) - f(&v[0]) - 0.5).abs() < 1e-5, "row {k}: {v:?}");
        assert!((f(&v[4]) - f(&v[1])).abs() < 1e-6, "row {k}: {v:?}");
    }
    for (k, (_, v)) in range[..100].iter().enumerate() {
        // Hovering nose down, leaning into the wind by some degrees: the
        // distance along x_B is the height, a little longer.
        let (truth, read) = (f(&v[0]), f(&v[1]));
        let (h, down) = heights[k];
        assert!(down > 0.95 && down < 1.0, "row {k}: cos {down}");
        assert!(
            (truth - h / down).abs() < 1e-4 * h,
            "row {k}: {truth} vs h {h}"
        );
        assert!(
            (read - (h + 0.2)).abs() < 1e-4 * h,
            "row {k}: {read} vs h {h}"
        );
    }
}

/// Issue 21: a motor out in hover is found, both motors are cut and the
/// flight ends in a crash with every CSV value finite and the recording
/// complete and verified.
#[test]
fn a_motor_out_in_hover_ends_with_the_motors_cut_and_a_complete_recording() {
    if !reader_available("a_motor_out_in_hover_ends_with_the_motors_cut_and_a_complete_recording") {
        return;
    }
    let dir = tempdir();
    let toml = dir.path().join("out.toml");
    std::fs::write(
        &toml,
        r#"
name = "motor-out"
duration = 30.0
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -100.0]
[[phases]]
kind = "setpoints"
duration_s = 30.0
steps = [{ t_s = 0.0, position_ned = [0.0, 0.0, -100.0] }]
[[faults]]
t_s = 5.0
kind = "motor_out"
side = "left"
"#,
    )
    .unwrap();
    let json = dir.path().join("f.json");
    let mut cmd = bin();
    cmd.arg(&toml).arg("-q").arg("--report").arg(&json);
    let rec = Recording::run(cmd, true).ok();
    let s = rec.verified();
    let report: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["outcome"], "crashed");
    let cut = report["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["event"] == "fault_detected" && e["detected"] == "motor_out")
        .unwrap_or_else(|| panic!("no motor_out detected: {report}"));
    assert_eq!(cut["failsafe"], "cut_motors");
    let t_cut = cut["t"].as_f64().unwrap();
    assert!((5.0..5.5).contains(&t_cut), "found at {t_cut} s");
    let csv = Csv::read(&rec.csv());
    for (k, row) in csv.rows.iter().enumerate() {
        for (name, v) in csv.header.iter().zip(row) {
            if let Ok(x) = v.parse::<f64>() {
                assert!(x.is_finite(), "row {k}: {name} = {v}");
            }
        }
    }
    let motors = csv.floats(["t", "delta_r_actual", "delta_l_actual"]);
    let after: Vec<_> = motors.iter().filter(|m| m[0] > t_cut + 0.05).collect();
    assert!(after.len() > 10, "the flight goes on after the cut");
    for m in after {
        assert_eq!((m[1], m[2]), (0.0, 0.0), "motors at t = {} s", m[0]);
    }
    let ev = events(&s);
    assert!(ev.iter().any(|e| e.starts_with("CRASH")), "{ev:?}");
}

/// An injected fault marks the aircraft in 3D while it is active: a box
/// labelled with its kind from its start, cleared at its end; nothing in a
/// flight without faults. A compared flight carries its own marker.
#[test]
fn an_active_fault_is_marked_on_the_aircraft() {
    if !reader_available("an_active_fault_is_marked_on_the_aircraft") {
        return;
    }
    let dir = tempdir();
    let toml = dir.path().join("fault.toml");
    std::fs::write(
        &toml,
        r#"
name = "degraded"
duration = 6.0
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -100.0]
[[phases]]
kind = "setpoints"
duration_s = 6.0
steps = [{ t_s = 0.0, position_ned = [0.0, 0.0, -100.0] }]
[[faults]]
t_s = 2.0
duration_s = 2.0
kind = "motor_degraded"
side = "right"
value = 0.8
"#,
    )
    .unwrap();
    let mut cmd = bin();
    cmd.arg(&toml).arg("-q");
    let rec = Recording::run(cmd, false).ok();
    rec.complete();
    let marks = entity_rows(&rec.rrd(), "/world/aircraft/fault");
    assert_eq!(
        marks,
        [
            (2_000_000_000, vec![Value::from("FAULT: motor_degraded")]),
            (4_000_000_000, vec![]),
        ],
        "marked from 2 s, cleared at 4 s"
    );
    let cmp = dir.path().join("cmp.rrd");
    let out = bin()
        .arg("compare")
        .arg(&toml)
        .arg(mission("vtol-steps.toml"))
        .args(["-q", "--save"])
        .arg(&cmp)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let compared = entity_rows(&cmp, "/flights/degraded/world/aircraft/fault");
    assert_eq!(compared, marks, "the compared flight is marked alike");
    let s = summary(&cmp);
    assert!(
        s["entities"]
            .get("/flights/vtol-steps/world/aircraft/fault")
            .is_none(),
        "no marker without faults"
    );
}
