//! Recordings read back: the binary run with `--save` into a temporary
//! directory, the file read by the real Rerun reader (Python
//! `rerun-sdk==0.36.3` through tests/helpers/rrd_summary.py) and, where
//! the CLI is there, `rerun rrd verify`.

use super::cli::stderr;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// Whether the Python reader is there; prints why a test is skipped.
/// `VSKYE_REQUIRE_RERUN=1` (CI) makes its absence a failure.
pub fn reader_available(test: &str) -> bool {
    let ok = Command::new("python3")
        .args([
            "-c",
            "import rerun.experimental; rerun.experimental.RrdReader",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        let msg = "the Rerun reader is missing (python3 with `pip install rerun-sdk==0.36.3`)";
        if std::env::var_os("VSKYE_REQUIRE_RERUN").is_some_and(|v| v == "1") {
            panic!("{test}: {msg}, and VSKYE_REQUIRE_RERUN=1");
        }
        eprintln!("SKIPPED {test}: {msg}");
    }
    ok
}

/// A run of the binary that saved `f.rrd` (and, when asked, `f.csv`) in a
/// temporary directory of its own, with its output.
pub struct Recording {
    pub dir: tempfile::TempDir,
    pub out: Output,
}

impl Recording {
    /// Runs `cmd --save DIR/f.rrd [--csv DIR/f.csv]` to the end.
    pub fn run(mut cmd: Command, with_csv: bool) -> Recording {
        let dir = tempfile::tempdir().unwrap();
        cmd.arg("--save").arg(dir.path().join("f.rrd"));
        if with_csv {
            cmd.arg("--csv").arg(dir.path().join("f.csv"));
        }
        let out = cmd.output().expect("running vskye-viz");
        Recording { dir, out }
    }

    pub fn rrd(&self) -> PathBuf {
        self.dir.path().join("f.rrd")
    }

    pub fn csv(&self) -> PathBuf {
        self.dir.path().join("f.csv")
    }

    pub fn stderr(&self) -> String {
        stderr(&self.out)
    }

    /// Asserts the run succeeded.
    pub fn ok(self) -> Self {
        assert!(self.out.status.success(), "{}", self.stderr());
        self
    }

    /// The file read back, complete (footer, one recording, the layout).
    pub fn complete(&self) -> Value {
        let s = summary(&self.rrd());
        assert_complete(&s);
        s
    }

    /// `complete` and `rerun rrd verify`.
    pub fn verified(&self) -> Value {
        let s = self.complete();
        rerun_verify(&self.rrd());
        s
    }
}

/// The summary of tests/helpers/rrd_summary.py.
pub fn summary(rrd: &Path) -> Value {
    let out = Command::new("python3")
        .arg(super::repo().join("tests/helpers/rrd_summary.py"))
        .arg(rrd)
        .output()
        .expect("running python3");
    assert!(
        out.status.success(),
        "rrd_summary.py failed: {}",
        stderr(&out)
    );
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("bad JSON from rrd_summary.py: {e}"))
}

/// `rerun rrd verify` too, when the CLI is there (it does not notice a
/// missing footer on its own, so it is a check in addition to `complete`).
pub fn rerun_verify(rrd: &Path) {
    match Command::new("rerun")
        .args(["rrd", "verify"])
        .arg(rrd)
        .output()
    {
        Ok(out) => assert!(
            out.status.success(),
            "rerun rrd verify {}: {}",
            rrd.display(),
            stderr(&out)
        ),
        Err(_) => eprintln!("note: no `rerun` CLI on PATH, `rerun rrd verify` not run"),
    }
}

pub fn assert_complete(s: &Value) {
    assert_eq!(
        s["complete"], true,
        "the recording is not complete: {}",
        s["error"]
    );
    assert_eq!(
        s["recordings"].as_array().map(Vec::len),
        Some(1),
        "{}",
        s["recordings"]
    );
    assert_eq!(s["recordings"][0]["application_id"], "vskye-viz");
    assert_eq!(s["blueprints"], 1, "the default layout is in the file");
}

/// Rows (time points) an entity has.
pub fn rows(s: &Value, entity: &str) -> u64 {
    s["entities"][entity]["rows"]
        .as_u64()
        .unwrap_or_else(|| panic!("no entity {entity}"))
}

/// The event log's texts, in order.
pub fn events(s: &Value) -> Vec<String> {
    s["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e[2].as_str().unwrap_or("").to_string())
        .collect()
}
