//! Injected faults (`[[faults]]`) in whole flights: the actuator faults
//! reach the plant and not the controller, the same seed flies the same
//! faulty flight, the log says when each fault began and cleared, and a
//! bad entry is a located error.

mod common;

use common::flight::{fly_text, trajectory_bits};
use vskye_core::faults::FaultKind;
use vskye_core::mission::Mission;
use vskye_core::params::Airframe;
use vskye_core::sim::Outcome;
use vskye_core::telemetry::{EventKind, Sample};

/// A 15 s hover at 100 m on the true state, with `faults` appended.
fn hover(faults: &str) -> String {
    format!(
        r#"
name = "hover with faults"
duration = 15.0
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -100.0]
[[phases]]
kind = "setpoints"
duration_s = 15.0
steps = [{{ t_s = 0.0, position_ned = [0.0, 0.0, -100.0] }}]
{faults}"#
    )
}

const DEGRADED: &str = r#"
[[faults]]
t_s = 5.0
kind = "motor_degraded"
side = "right"
value = 0.7
"#;

/// The sample at time `t` (s).
fn at(samples: &[Sample], t: f64) -> usize {
    samples
        .iter()
        .position(|s| (s.t - t).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no sample at {t} s"))
}

#[test]
fn a_degraded_motor_gives_exactly_its_fraction_of_the_command() {
    let f = fly_text(&hover(DEGRADED));
    let k = Airframe::default().k_thrust_n;
    let i5 = at(&f.samples, 5.0);
    // Ideal actuators: a sample's reached position is the previous step's
    // command as the plant received it.
    for w in f.samples.windows(2) {
        let (sent, reached) = (&w[0], &w[1]);
        let factor = if sent.t >= 5.0 - 1e-9 { 0.7 } else { 1.0 };
        assert_eq!(
            reached.actual.delta_r,
            factor * sent.cmd.delta_r,
            "t = {}",
            sent.t
        );
        assert_eq!(reached.actual.delta_l, sent.cmd.delta_l, "t = {}", sent.t);
        assert_eq!(reached.thrust_axial_n[0], k * reached.actual.delta_r);
    }
    // The right rotor's thrust drops to 70 % the step the fault begins
    // (the controller's command is still the hover's).
    let (before, after) = (&f.samples[i5], &f.samples[i5 + 1]);
    let ratio = after.thrust_axial_n[0] / before.thrust_axial_n[0];
    let cmd_ratio = before.cmd.delta_r / f.samples[i5 - 1].cmd.delta_r;
    assert!((ratio - 0.7 * cmd_ratio).abs() < 1e-12, "{ratio}");
    assert!(ratio < 0.75, "{ratio}");
    // The sample says which faults are active.
    assert!(f.samples[i5 - 1].faults.is_empty());
    assert!(f.samples[i5..]
        .iter()
        .all(|s| s.faults.contains(FaultKind::MotorDegraded)));
    // The log: injected once, at 5 s, with its side and value; never cleared.
    let faults: Vec<_> = f
        .report
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::Fault { .. }))
        .collect();
    assert_eq!(faults.len(), 1, "{faults:?}");
    assert_eq!(faults[0].t, 5.0);
    assert_eq!(
        faults[0].kind.to_string(),
        "fault injected: motor_degraded right 0.7"
    );
    let json = serde_json::to_value(faults[0]).unwrap();
    assert_eq!(json["event"], "fault");
    assert_eq!(json["kind"], "motor_degraded");
    assert_eq!(json["side"], "right");
    assert_eq!(json["value"], 0.7);
    assert_eq!(json["cleared"], false);
}

#[test]
fn the_same_seed_flies_the_same_faulty_flight() {
    let text = hover(DEGRADED);
    let a = fly_text(&text);
    let b = fly_text(&text);
    assert_eq!(trajectory_bits(&a.samples), trajectory_bits(&b.samples));
    // And the fault changed the flight: the clean hover differs after 5 s.
    let clean = fly_text(&hover(""));
    let i5 = at(&a.samples, 5.0);
    assert_eq!(
        trajectory_bits(&a.samples[..=i5]),
        trajectory_bits(&clean.samples[..=i5])
    );
    assert_ne!(trajectory_bits(&a.samples), trajectory_bits(&clean.samples));
}

#[test]
fn a_fault_with_a_duration_clears_and_the_log_says_so() {
    let f = fly_text(&hover(
        r#"
[[faults]]
t_s = 2.0
duration_s = 1.5
kind = "servo_offset"
side = "left"
value = 3.0
"#,
    ));
    let events: Vec<_> = f
        .report
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Fault { cleared, .. } => Some((e.t, *cleared)),
            _ => None,
        })
        .collect();
    assert_eq!(events, [(2.0, false), (3.5, true)]);
    let off = 3f64.to_radians();
    for w in f.samples.windows(2) {
        let (sent, reached) = (&w[0], &w[1]);
        let offset = if (2.0..3.5 - 1e-9).contains(&sent.t) {
            off
        } else {
            0.0
        };
        assert_eq!(
            reached.actual.lambda_l,
            sent.cmd.lambda_l + offset,
            "t = {}",
            sent.t
        );
        assert_eq!(reached.actual.lambda_r, sent.cmd.lambda_r);
    }
}

#[test]
fn a_motor_out_in_hover_crashes_with_a_finite_trajectory() {
    let f = fly_text(&hover(
        r#"
[[faults]]
t_s = 3.0
kind = "motor_out"
side = "left"
"#,
    ));
    assert_eq!(f.report.outcome, Outcome::Crashed, "{:?}", f.report.crash);
    assert!(f.samples.iter().all(|s| s.state.is_finite()));
    let i3 = at(&f.samples, 3.0);
    assert!(f.samples[i3 + 1..]
        .iter()
        .all(|s| s.actual.delta_l == 0.0 && s.thrust_axial_n[1] == 0.0));
}

/// A hover on sensors, seed 3, with `faults`.
fn sensed_hover(faults: &str) -> String {
    hover(&format!("[sensors]\nenabled = true\n{faults}")).replacen(
        "duration = 15.0",
        "duration = 15.0\nseed = 3",
        1,
    )
}

#[test]
fn a_baro_step_reaches_the_reading_the_estimator_gets() {
    let step = r#"
[[faults]]
t_s = 4.0
kind = "baro_step"
value = 3.0
"#;
    let faulty = fly_text(&sensed_hover(step));
    let again = fly_text(&sensed_hover(step));
    assert_eq!(
        trajectory_bits(&faulty.samples),
        trajectory_bits(&again.samples)
    );
    let clean = fly_text(&sensed_hover(""));
    // The flights are the same to the fault; its first reading is 3 m
    // high (the same noise draws: faults do not touch the streams).
    let i4 = at(&faulty.samples, 4.0);
    let first_diff = faulty
        .samples
        .iter()
        .zip(&clean.samples)
        .position(|(a, b)| {
            trajectory_bits(std::slice::from_ref(a)) != trajectory_bits(std::slice::from_ref(b))
        });
    // The command at 4 s is the first to fly on the stepped reading; the
    // state then is still the clean flight's.
    assert_eq!(first_diff, Some(i4));
    assert_eq!(faulty.samples[i4].state, clean.samples[i4].state);
    let baro = |s: &Sample| s.sensed.as_ref().and_then(|x| x.baro_altitude_m);
    let (a, b) = (&faulty.samples[i4], &clean.samples[i4]);
    let d = baro(a).expect("a baro reading at 4 s") - baro(b).unwrap();
    assert!((d - 3.0).abs() < 1e-9, "{d}");
    assert_eq!(baro(&faulty.samples[i4 - 1]), baro(&clean.samples[i4 - 1]));
}

fn load_err(text: &str) -> vskye_core::mission::MissionError {
    Mission::from_toml(text, "f.toml", None).expect_err("a bad fault entry")
}

#[test]
fn bad_fault_entries_are_located_errors() {
    let bad_side = load_err(&hover(
        "[[faults]]\nt_s = 1.0\nkind = \"motor_out\"\nside = \"middle\"\n",
    ));
    assert_eq!(
        bad_side.field.as_deref(),
        Some("faults[0].side"),
        "{bad_side}"
    );
    assert!(bad_side.line.is_some(), "{bad_side}");
    assert!(bad_side.message.contains("`right`"), "{bad_side}");

    let no_side = load_err(&hover("[[faults]]\nt_s = 1.0\nkind = \"motor_out\"\n"));
    assert_eq!(
        no_side.field.as_deref(),
        Some("faults[0].side"),
        "{no_side}"
    );
    assert!(no_side.to_string().contains("needs `side`"), "{no_side}");

    let second = load_err(&hover(
        "[[faults]]\nt_s = 1.0\nkind = \"motor_out\"\nside = \"left\"\n\
         [[faults]]\nt_s = 2.0\nkind = \"motor_degraded\"\nside = \"left\"\nvalue = 1.5\n",
    ));
    assert_eq!(second.field.as_deref(), Some("faults[1].value"), "{second}");
    let line = (hover("").lines().count() + 9, 1);
    assert_eq!(
        (second.line, second.col),
        (Some(line.0), Some(line.1)),
        "{second}"
    );

    let unknown = load_err(&hover(
        "[[faults]]\nt_s = 1.0\nkind = \"motor_out\"\nside = \"left\"\nvalu = 1.0\n",
    ));
    assert!(unknown.message.contains("unknown key `valu`"), "{unknown}");

    let no_sensors = load_err(&hover("[[faults]]\nt_s = 1.0\nkind = \"gnss_loss\"\n"));
    assert_eq!(
        no_sensors.field.as_deref(),
        Some("faults[0].kind"),
        "{no_sensors}"
    );
    assert!(
        no_sensors.message.contains("[sensors] enabled"),
        "{no_sensors}"
    );
}

#[test]
fn check_lists_the_faults() {
    let m = common::mission_str(&hover(DEGRADED));
    let plan = vskye_core::plan::describe(&m);
    assert!(
        plan.contains("t = 5 s for good: motor_degraded right 0.7"),
        "{plan}"
    );
}

#[test]
fn a_campaign_edit_moves_a_fault() {
    use vskye_core::campaign::KeyPath;
    let mut table: toml::Table = hover(DEGRADED).parse().unwrap();
    KeyPath::parse("faults[0].t_s")
        .unwrap()
        .set(&mut table, toml::Value::Float(7.5))
        .unwrap();
    let m = common::mission_str(&toml::to_string(&table).unwrap());
    assert_eq!(m.faults[0].t_s, 7.5);
}

#[test]
fn the_binary_writes_the_same_csv_twice_with_the_active_faults() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("m.toml");
    std::fs::write(&toml, hover(DEGRADED)).unwrap();
    let run = |name: &str| {
        let csv = dir.path().join(name);
        let out = common::cli::bin()
            .arg(&toml)
            .arg("--fast")
            .arg("--csv")
            .arg(&csv)
            .output()
            .unwrap();
        common::cli::ok(&out);
        // The event log is printed on stderr.
        (
            common::cli::stderr(&out),
            std::fs::read_to_string(&csv).unwrap(),
        )
    };
    let ((out, a), (_, b)) = (run("a.csv"), run("b.csv"));
    assert_eq!(a, b);
    assert!(
        out.contains("fault injected: motor_degraded right 0.7"),
        "{out}"
    );
    let lines: Vec<&str> = a.lines().collect();
    let col = lines[0]
        .split(',')
        .position(|c| c == "faults")
        .unwrap_or_else(|| panic!("{}", lines[0]));
    let faults = |row: &str| row.split(',').nth(col).unwrap().to_string();
    // Rows at 4.98 s and 5 s: the fault's column fills from 5 s on.
    assert!(lines[250].starts_with("4.98,") && faults(lines[250]).is_empty());
    assert!(lines[251].starts_with("5,") && faults(lines[251]) == "motor_degraded");
}
