//! `vskye-viz compare` (issue 22): flights of missions and of the values of
//! a `--vary` key in one recording, read back by the real Rerun reader
//! (Python `rerun-sdk==0.36.3`; skipped without it unless
//! `VSKYE_REQUIRE_RERUN=1`), and its JSON report.

mod common;

use common::cli::{bin, stderr, stdout};
use common::mission_path as mission;
use serde_json::Value;
use std::path::Path;

/// The varied comparison of the step schedule.
const GAINS: &str = r#"controller.gains=["tuned","published"]"#;

fn report(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn differing(r: &Value) -> Vec<String> {
    r["differing_keys"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["key"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_mission_compared_with_itself_differs_in_no_key() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("cmp.json");
    let out = bin()
        .arg("compare")
        .arg(mission("vtol-steps.toml"))
        .arg(mission("vtol-steps.toml"))
        .arg("--report")
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("differing keys: none"),
        "{}",
        stdout(&out)
    );
    let r = report(&json);
    assert_eq!(differing(&r), Vec::<String>::new());
    let f = r["flights"].as_array().unwrap();
    assert_eq!(f.len(), 2);
    assert_ne!(f[0]["label"], f[1]["label"], "distinct labels");
    // The same flight twice: the same figures.
    assert_eq!(f[0]["metrics"], f[1]["metrics"]);
}

#[test]
fn vary_flies_each_value_and_the_report_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("cmp.json");
    let out = bin()
        .arg("compare")
        .arg(mission("vtol-steps.toml"))
        .args(["--vary", GAINS, "-q", "--report"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let r = report(&json);
    // The set's name, then the loop gains it resolves to (nothing else).
    let keys = differing(&r);
    assert_eq!(keys[0], "controller.gains", "{keys:?}");
    assert!(
        keys[1..].iter().all(|k| k.starts_with("controller.vtol.")),
        "{keys:?}"
    );
    let f = r["flights"].as_array().unwrap();
    let labels: Vec<&str> = f.iter().map(|x| x["label"].as_str().unwrap()).collect();
    assert_eq!(
        labels,
        ["controller.gains=tuned", "controller.gains=published"]
    );
    let ise = |i: usize| f[i]["metrics"]["ise.0.altitude"].as_f64();
    assert!(
        ise(0).is_some() && ise(1).is_some() && ise(0) != ise(1),
        "{:?} {:?}",
        ise(0),
        ise(1)
    );
    let bad = bin()
        .arg("compare")
        .arg(mission("vtol-steps.toml"))
        .args(["--vary", "controller.gains"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(stderr(&bad).contains("KEY=TOML_ARRAY"), "{}", stderr(&bad));
}

#[cfg(feature = "viz")]
mod recording {
    use super::*;
    use common::rrd::{reader_available, summary};
    use std::process::Command;

    /// The rows of one entity (tests/helpers/rrd_scalars.py).
    fn entity_rows(rrd: &Path, entity: &str) -> Vec<Value> {
        let out = Command::new("python3")
            .arg(common::repo().join("tests/helpers/rrd_scalars.py"))
            .arg(rrd)
            .arg(entity)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        serde_json::from_slice::<Value>(&out.stdout)
            .unwrap()
            .as_array()
            .unwrap()
            .clone()
    }

    #[test]
    fn one_recording_holds_both_flights_every_plot_and_the_diff() {
        if !reader_available("one_recording_holds_both_flights_every_plot_and_the_diff") {
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let rrd = dir.path().join("cmp.rrd");
        let out = bin()
            .arg("compare")
            .arg(mission("vtol-steps.toml"))
            .args(["--vary", GAINS, "-q", "--save"])
            .arg(&rrd)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let s = summary(&rrd);
        assert_eq!(s["complete"], true, "{}", s["error"]);
        let entities: Vec<String> = s["entities"]
            .as_object()
            .unwrap()
            .keys()
            .map(|k| k.replace('\\', ""))
            .collect();
        let flights = ["controller.gains=tuned", "controller.gains=published"];
        for f in flights {
            for e in [
                "world/aircraft",
                "world/trajectory",
                "plots/vtol/position",
                "plots/vtol/altitude",
                "plots/vtol/heading",
                "plots/fixed_wing/yaw",
                "plots/actuators/throttle",
                "plots/actuators/tilt",
                "plots/airspeed",
                "plots/aero/alpha_beta",
            ] {
                let p = format!("/flights/{f}/{e}");
                assert!(entities.contains(&p), "{p} missing");
            }
        }
        let under: Vec<&String> = entities
            .iter()
            .filter(|e| e.starts_with("/flights/") && e.ends_with("/world/aircraft"))
            .collect();
        assert_eq!(under.len(), 2, "{under:?}");
        let diff = entity_rows(&rrd, "/compare/diff");
        let text = diff[0][1].as_str().unwrap();
        assert!(text.contains("`controller.gains`"), "{text}");
        let ise = text
            .lines()
            .find(|l| l.starts_with("| `ise.0.altitude`"))
            .unwrap_or_else(|| panic!("no ISE row: {text}"));
        let cells: Vec<&str> = ise.split('|').map(str::trim).collect();
        assert!(
            cells[2].parse::<f64>().is_ok() || cells[2].contains('✓'),
            "{ise}"
        );
        assert!(
            cells[3].parse::<f64>().is_ok() || cells[3].contains('✓'),
            "{ise}"
        );
        assert_eq!(ise.matches('✓').count(), 1, "the better one marked: {ise}");
    }

    #[test]
    fn each_flight_is_the_mission_flown_alone() {
        if !reader_available("each_flight_is_the_mission_flown_alone") {
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let (cmp, solo) = (dir.path().join("cmp.rrd"), dir.path().join("solo.rrd"));
        let out = bin()
            .arg("compare")
            .arg(mission("vtol-steps.toml"))
            .args(["--vary", GAINS, "-q", "--save"])
            .arg(&cmp)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let out = bin()
            .arg(mission("vtol-steps.toml"))
            .args(["-q", "--save"])
            .arg(&solo)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        for plot in [
            "plots/vtol/altitude",
            "plots/vtol/position",
            "plots/actuators/throttle",
        ] {
            let alone = entity_rows(&solo, &format!("/{plot}"));
            let compared = entity_rows(&cmp, &format!("/flights/controller.gains=tuned/{plot}"));
            assert!(alone.len() > 4000, "{plot}: {} rows", alone.len());
            assert!(
                compared == alone,
                "{plot}: {} rows compared, {} alone, first difference at {:?}",
                compared.len(),
                alone.len(),
                compared.iter().zip(&alone).position(|(a, b)| a != b)
            );
        }
    }

    fn free_port() -> u16 {
        std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port()
    }

    /// `compare --serve`, headless: the web viewer's page is served over
    /// HTTP, a client pulling from the gRPC server gets both flights after
    /// the logging is over, and Ctrl-C ends it cleanly.
    #[cfg(feature = "serve")]
    #[test]
    fn serve_holds_the_comparison_for_a_browser() {
        use std::io::{Read as _, Write as _};
        use std::process::Stdio;
        use std::time::{Duration, Instant};
        if !reader_available("serve_holds_the_comparison_for_a_browser") {
            return;
        }
        let Some(rerun) = Command::new("python3")
            .args(["-c", "import os, rerun_cli; print(os.path.join(os.path.dirname(rerun_cli.__file__), 'rerun'))"])
            .output()
            .ok()
            .map(|o| std::path::PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()))
            .filter(|p| p.is_file())
        else {
            eprintln!("SKIPPED: no `rerun` CLI to pull from the server");
            return;
        };
        let (grpc, web, own) = (free_port(), free_port(), free_port());
        let mut served = bin()
            .arg("compare")
            .arg(mission("vtol-steps.toml"))
            .args(["--vary", GAINS, "-q", "--serve"])
            .args([
                "--grpc-port",
                &grpc.to_string(),
                "--web-port",
                &web.to_string(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut err = served.stderr.take().unwrap();
        let mut text = String::new();
        let start = Instant::now();
        while !text.contains("Ctrl-C to stop") {
            let mut buf = [0u8; 512];
            let n = err.read(&mut buf).unwrap();
            assert!(
                n > 0 && start.elapsed() < Duration::from_secs(120),
                "{text}"
            );
            text.push_str(&String::from_utf8_lossy(&buf[..n]));
        }
        let url = format!("http://127.0.0.1:{web}/?url=rerun%2Bhttp://127.0.0.1:{grpc}/proxy");
        assert!(text.contains(&url), "{text}");
        let mut http = std::net::TcpStream::connect(("127.0.0.1", web)).unwrap();
        write!(http, "GET / HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n").unwrap();
        let mut page = String::new();
        http.read_to_string(&mut page).unwrap();
        assert!(
            page.starts_with("HTTP/1.1 200") || page.starts_with("HTTP/1.0 200"),
            "{page}"
        );
        assert!(page.contains("<html"), "{page}");
        // A client pulling what the server holds, after the logging is over.
        let dir = tempfile::tempdir().unwrap();
        let pulled = dir.path().join("pulled.rrd");
        let mut client = Command::new(rerun)
            .arg("--save")
            .arg(&pulled)
            .args(["--port", &own.to_string()])
            .arg(format!("rerun+http://127.0.0.1:{grpc}/proxy"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_secs(8));
        let _ = client.kill();
        let _ = client.wait();
        let _ = Command::new("kill")
            .args(["-s", "INT", "--"])
            .arg(served.id().to_string())
            .status();
        let status = served.wait().unwrap();
        assert!(status.success(), "{status:?}");
        let s = summary(&pulled);
        for f in ["controller.gains\\=tuned", "controller.gains\\=published"] {
            let e = format!("/flights/{f}/plots/vtol/altitude");
            assert!(s["entities"].get(&e).is_some(), "{e} not served");
        }
    }
}
