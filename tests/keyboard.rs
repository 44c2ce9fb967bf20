//! Flying from the keyboard: the key map, the recorded script, and the
//! binary driven in a real terminal (tmux) as a person would.

mod common;

use common::cli::{bin, run_ok, stderr, with_csv, BIN};
use common::csv::Csv;
use std::path::Path;
use std::process::Command;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use vskye_core::keyboard::{action_for, recorded_inputs, script_toml, Action, Key};
use vskye_core::mission::Mission;
use vskye_core::run::{run, Control, Pacing, RunOptions, Sink, SinkError};
use vskye_core::sim::{Report, SetpointCommand, Simulation, StepOutput};
use vskye_core::telemetry::{Mode, Sample};

#[test]
fn keys_nudge_the_setpoint_of_the_mode_flown() {
    use SetpointCommand as C;
    let v = Mode::Vtol;
    assert_eq!(
        action_for(Key::Up, v),
        Action::Command(C::Move {
            north_m: 1.0,
            east_m: 0.0,
            up_m: 0.0
        })
    );
    assert_eq!(
        action_for(Key::Char('a'), v),
        Action::Command(C::Move {
            north_m: 0.0,
            east_m: -1.0,
            up_m: 0.0
        })
    );
    assert_eq!(
        action_for(Key::PageUp, v),
        Action::Command(C::Move {
            north_m: 0.0,
            east_m: 0.0,
            up_m: 1.0
        })
    );
    assert_eq!(
        action_for(Key::Char('.'), v),
        Action::Command(C::Turn { delta_deg: 10.0 })
    );
    assert_eq!(
        action_for(Key::Char('t'), v),
        Action::Command(C::Transition)
    );
    let fw = Mode::FixedWing;
    assert_eq!(
        action_for(Key::Up, fw),
        Action::Command(C::Airspeed { delta_m_s: 1.0 })
    );
    assert_eq!(
        action_for(Key::Left, fw),
        Action::Command(C::Turn { delta_deg: -10.0 })
    );
    assert_eq!(
        action_for(Key::Char('f'), fw),
        Action::Command(C::Altitude { delta_m: -5.0 })
    );
    assert_eq!(
        action_for(Key::Char('b'), fw),
        Action::Command(C::BackTransition)
    );
    assert_eq!(action_for(Key::Char(' '), v), Action::TogglePause);
    assert_eq!(action_for(Key::Char(']'), v), Action::Faster);
    assert_eq!(action_for(Key::Char('['), v), Action::Slower);
    assert_eq!(action_for(Key::Char('?'), v), Action::Help);
    assert_eq!(action_for(Key::Char('q'), v), Action::Quit);
    assert_eq!(action_for(Key::Ctrl('c'), v), Action::Quit);
}

/// Keeps every sample a run produced.
struct Collect(Arc<Mutex<Vec<Sample>>>);

impl Sink for Collect {
    fn name(&self) -> &str {
        "collect"
    }
    fn sample(&mut self, out: &StepOutput) -> Result<(), SinkError> {
        self.0.lock().unwrap().push(out.sample.clone());
        Ok(())
    }
    fn finish(&mut self, _: &Report, _: u64) -> Result<(), SinkError> {
        Ok(())
    }
}

#[test]
fn a_live_session_over_a_scripted_one_replays_bit_for_bit() {
    use SetpointCommand as C;
    // The mission has scripted inputs of its own; live commands arrive
    // in between (and possibly at the same steps) from another thread.
    let text = common::mission_text("hover.toml")
        + "\n[[inputs]]\nt = 0.5\ncommand = \"move\"\nnorth_m = 2.0\n\n[[inputs]]\nt = 1.0\ncommand = \"turn\"\ndelta_deg = 15.0\n\n[[inputs]]\nt = 1.5\ncommand = \"move\"\nup_m = -1.0\n";
    let mission = Mission::from_toml(&text, "hover+inputs.toml", None).unwrap();
    let sim = Simulation::new(mission.clone()).unwrap();
    let ts = sim.control_period();
    let samples = Arc::new(Mutex::new(Vec::new()));
    let (tx, rx) = crossbeam_channel::unbounded();
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let opts = RunOptions {
        pacing: Pacing::Speed(10.0),
        lossless: true,
        stop,
        controls: Some(rx),
        status: None,
    };
    let sinks: Vec<Box<dyn Sink>> = vec![Box::new(Collect(samples.clone()))];
    let runner = std::thread::spawn(move || run(sim, sinks, opts));
    let live = [
        C::Move {
            north_m: 0.0,
            east_m: 1.0,
            up_m: 0.0,
        },
        C::Turn { delta_deg: -10.0 },
        C::Move {
            north_m: 0.0,
            east_m: 0.0,
            up_m: 1.0,
        },
        C::Move {
            north_m: 0.0,
            east_m: 1.0,
            up_m: 0.0,
        },
        C::Airspeed { delta_m_s: 1.0 },
    ];
    for c in live {
        std::thread::sleep(Duration::from_millis(37));
        tx.send(Control::Apply(c)).unwrap();
    }
    std::thread::sleep(Duration::from_millis(100));
    tx.send(Control::Stop).unwrap();
    let result = runner.join().unwrap();
    let live_samples = samples.lock().unwrap().clone();

    let inputs = recorded_inputs(&result.report, ts);
    // The airspeed nudge is ignored in hover, but it is recorded too: the
    // first command of any kind hands the aircraft to the user.
    assert_eq!(inputs.len(), 3 + live.len(), "{inputs:?}");
    assert!(
        inputs.iter().all(|(t, _)| (t * 50.0).round() / 50.0 == *t),
        "{inputs:?}"
    );
    let stop_t = result.report.sim_time_s;
    let script = script_toml(&text, &mission, &inputs, Some(stop_t)).unwrap();
    let replayed = Mission::from_toml(&script, "script.toml", None)
        .unwrap_or_else(|e| panic!("{e}\n{script}"));
    assert_eq!(replayed.inputs.len(), inputs.len());
    let again = common::flight::fly(replayed).samples;
    assert_eq!(again.len(), live_samples.len());
    let n = again.len();
    // Every sample identical but the last: the live stop zeroes that
    // one's command and references; its state is the same.
    assert_eq!(&again[..n - 1], &live_samples[..n - 1]);
    assert_eq!(again[n - 1].state, live_samples[n - 1].state);
    // The live nudges moved the reference: east 2 m, net heading +5°.
    let r = again[n - 2].refs;
    assert_eq!((r.p_ned.x, r.p_ned.y, r.p_ned.z), (2.0, 2.0, -200.0));
    assert!((r.heading.unwrap().to_degrees() - 5.0).abs() < 1e-9);
}

// ---------------------------------------------------------------------------
// In a real terminal.

/// A private tmux server, killed when dropped.
struct Tmux {
    /// The server's socket, inside the test's temporary directory.
    socket: std::path::PathBuf,
}

impl Tmux {
    fn start(dir: &Path, name: &str, command: &str) -> Option<Tmux> {
        if Command::new("tmux")
            .arg("-V")
            .output()
            .map(|o| !o.status.success())
            .unwrap_or(true)
        {
            // CI sets VSKYE_REQUIRE_TMUX so that a missing tmux fails there.
            assert!(
                std::env::var_os("VSKYE_REQUIRE_TMUX").is_none(),
                "tmux is required (VSKYE_REQUIRE_TMUX is set) but not installed"
            );
            eprintln!("tmux is not installed: skipping the terminal test");
            return None;
        }
        let socket = dir.join(format!("tmux-{name}.sock"));
        let t = Tmux { socket };
        let st = t
            .cmd()
            .args([
                "new-session",
                "-d",
                "-s",
                "k",
                "-x",
                "200",
                "-y",
                "50",
                "-c",
            ])
            .arg(dir)
            .arg(command)
            .status()
            .unwrap();
        assert!(st.success(), "tmux new-session failed");
        Some(t)
    }
    fn cmd(&self) -> Command {
        let mut c = Command::new("tmux");
        c.arg("-S").arg(&self.socket).args(["-f", "/dev/null"]);
        c.env("TERM", "xterm-256color");
        c
    }
    fn send(&self, keys: &[&str]) {
        let st = self
            .cmd()
            .args(["send-keys", "-t", "k"])
            .args(keys)
            .status()
            .unwrap();
        assert!(st.success());
    }
    fn screen(&self) -> String {
        let out = self
            .cmd()
            .args(["capture-pane", "-p", "-t", "k"])
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    }
    /// Waits until the screen satisfies `ok`, returning it.
    fn wait_for(&self, what: &str, ok: impl Fn(&str) -> bool) -> String {
        let t0 = Instant::now();
        loop {
            let s = self.screen();
            if ok(&s) {
                return s;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "timed out waiting for {what}; screen:\n{s}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.cmd().arg("kill-server").status();
    }
}

fn wait_file(p: &Path) -> String {
    let t0 = Instant::now();
    while !p.exists() || std::fs::read_to_string(p).unwrap().is_empty() {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "{} never appeared",
            p.display()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_millis(100));
    std::fs::read_to_string(p).unwrap()
}

/// The terminal is back in cooked mode, echoing.
fn assert_cooked(stty: &str) {
    let words: Vec<&str> = stty.split_whitespace().collect();
    assert!(
        words.contains(&"icanon") && words.contains(&"echo"),
        "terminal left raw: {stty}"
    );
}

fn session_command(extra: &str) -> String {
    let mission = common::mission_path("hover.toml");
    format!(
        "'{BIN}' --keys '{}' {extra}; echo $? > exit.txt; stty -a > stty.txt; sleep 60",
        mission.display()
    )
}

/// A keyboard session of `hover.toml` in a tmux pane, once its status line
/// shows; `None` (the test skips) when tmux is missing.
fn started_session(d: &Path, name: &str, extra: &str) -> Option<Tmux> {
    let tmux = Tmux::start(d, name, &session_command(extra))?;
    tmux.wait_for("the status line", |s| {
        s.contains("vtol") && s.contains("pos N")
    });
    Some(tmux)
}

/// The simulated time on the status line (`… t   1.23 s …`).
fn status_time_s(screen: &str) -> Option<f64> {
    let words: Vec<&str> = screen.split_whitespace().collect();
    words
        .windows(3)
        .find(|w| w[0] == "t" && w[2] == "s")
        .and_then(|w| w[1].parse().ok())
}

/// The session's program exited with status 0 and left the terminal cooked.
fn assert_ended_cleanly(d: &Path, tmux: &Tmux) {
    assert_eq!(
        wait_file(&d.join("exit.txt")).trim(),
        "0",
        "screen:\n{}",
        tmux.screen()
    );
    assert_cooked(&wait_file(&d.join("stty.txt")));
}

#[test]
fn fly_from_the_keyboard_in_a_terminal_then_replay_the_script() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cmd = session_command("--csv a.csv --report r.json --record-script s.toml --speed 4");
    let Some(tmux) = Tmux::start(d, "fly", &cmd) else {
        return;
    };
    tmux.wait_for("the status line", |s| {
        s.contains("vtol") && s.contains("pos N 0.0 E 0.0 alt 200.0 m")
    });
    tmux.send(&["Up"]);
    tmux.wait_for("the first nudge", |s| {
        s.contains("set N 1.0 E 0.0 alt 200.0 m")
    });
    tmux.send(&["Right", "r", "."]);
    tmux.wait_for("the other nudges", |s| {
        s.contains("set N 1.0 E 1.0 alt 201.0 m hdg 10°")
    });
    tmux.send(&["?"]);
    tmux.wait_for("the key map", |s| {
        s.contains("north +1 m") && s.contains("back-transition")
    });
    tmux.send(&["p"]);
    tmux.wait_for("pause", |s| s.contains("PAUSED"));
    tmux.send(&["p", "]"]);
    tmux.wait_for("resume at ×8", |s| {
        s.lines().any(|l| l.contains("▶") && l.contains("×8"))
    });
    // The aircraft follows: 1 m north, 1 m east, 1 m up.
    tmux.wait_for("the aircraft to follow", |s| {
        s.contains("pos N 1.0 E 1.0 alt 201.0 m")
    });
    tmux.send(&["q"]);
    assert_ended_cleanly(d, &tmux);
    let screen = tmux.screen();
    assert!(
        screen.contains("stopped by the user") && screen.contains("recorded 4 setpoint change(s)"),
        "{screen}"
    );

    // The recording: the references moved and the events say why.
    let csv = Csv::read(&d.join("a.csv"));
    let col = |n: &str| csv.col(n);
    let (header, rows) = (&csv.header, &csv.rows);
    let last_ref = &rows[rows.len() - 2];
    assert_eq!(
        (
            &*last_ref[col("x_ref")],
            &*last_ref[col("y_ref")],
            &*last_ref[col("z_ref")]
        ),
        ("1", "1", "-201")
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("r.json")).unwrap()).unwrap();
    assert_eq!(report["outcome"], "stopped");
    let changes: Vec<&str> = report["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["event"] == "setpoint_change")
        .map(|e| e["description"].as_str().unwrap())
        .collect();
    assert_eq!(
        changes,
        [
            "move N +1 m, E +0 m, up +0 m",
            "move N +0 m, E +1 m, up +0 m",
            "move N +0 m, E +0 m, up +1 m",
            "turn +10°"
        ]
    );

    // The script checks and replays the flight.
    let script = d.join("s.toml");
    let m = Mission::load(&script).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.inputs.len(), 4);
    assert_eq!(m.duration_s, Some(report["sim_time_s"].as_f64().unwrap()));
    run_ok(bin().arg("check").arg(&script));
    let mut cmd = bin();
    cmd.current_dir(d).args(["s.toml", "--quiet"]);
    let (
        _,
        Csv {
            header: h2,
            rows: replay,
        },
    ) = with_csv(cmd, &d.join("b.csv"));
    assert_eq!(&h2, header);
    assert_eq!(replay.len(), rows.len());
    let n = rows.len();
    // Row for row the same text (same f64 bits), but the last row's
    // command and reference columns, which the live stop leaves empty.
    assert_eq!(&replay[..n - 1], &rows[..n - 1]);
    let state_cols = [
        "t", "x", "y", "z", "u", "v", "w", "q0", "q1", "q2", "q3", "p", "q", "r", "airspeed",
        "mode",
    ];
    for c in state_cols {
        assert_eq!(replay[n - 1][col(c)], rows[n - 1][col(c)], "last row, {c}");
    }
}

#[test]
fn ctrl_c_in_raw_mode_quits_cleanly_and_restores_the_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let Some(tmux) = started_session(d, "ctrlc", "--csv c.csv --record-script c.toml") else {
        return;
    };
    tmux.send(&["Left"]);
    tmux.wait_for("the nudge", |s| s.contains("set N 0.0 E -1.0"));
    // Flown a while (the status line's `t`), so the CSV has rows to check
    // however fast the nudge showed.
    tmux.wait_for("t ≥ 0.5 s", |s| {
        status_time_s(s).is_some_and(|t| t >= 0.5)
    });
    tmux.send(&["C-c"]);
    assert_ended_cleanly(d, &tmux);
    // The CSV was finished: every row complete.
    let Csv { header, rows } = Csv::read(&d.join("c.csv"));
    assert!(rows.len() > 10 && rows.iter().all(|r| r.len() == header.len()));
    let m = Mission::load(&d.join("c.toml")).unwrap();
    assert_eq!(m.inputs.len(), 1);
}

#[test]
fn keys_without_a_terminal_is_an_error_not_a_hang() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .arg("--keys")
        .arg(common::mission_path("hover.toml"))
        .arg("--csv")
        .arg(dir.path().join("x.csv"))
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("needs an interactive terminal"));
    // --record-script only makes sense with --keys.
    let out = bin()
        .args(["--record-script", "s.toml", "--csv", "x.csv"])
        .output()
        .unwrap();
    assert!(!out.status.success());
}

#[test]
fn sigterm_ends_the_session_and_restores_the_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let Some(tmux) = started_session(d, "term", "--csv t.csv") else {
        return;
    };
    // The shell in the pane, then its child: the simulator.
    let out = tmux
        .cmd()
        .args(["list-panes", "-t", "k", "-F", "#{pane_pid}"])
        .output()
        .unwrap();
    let shell: u32 = String::from_utf8_lossy(&out.stdout).trim().parse().unwrap();
    let children = std::fs::read_to_string(format!("/proc/{shell}/task/{shell}/children")).unwrap();
    let pid: u32 = children
        .split_whitespace()
        .next()
        .expect("the simulator runs")
        .parse()
        .unwrap();
    assert!(Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .unwrap()
        .success());
    assert_ended_cleanly(d, &tmux);
    assert!(tmux.screen().contains("stopped by the user"));
}
