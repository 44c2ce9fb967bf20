//! The landing controller in whole flights (`src/landing.rs`; its done
//! logic is unit-tested there): a land phase and the land command end on
//! its land detector with the motors cut, and a user taking a land phase
//! over gets the VTOL cascade back.

mod common;

use common::flight::{fly_text, Flight};
use common::text::{hold, hover_at};
use vskye_core::rotors::Actuators;
use vskye_core::sim::Outcome;
use vskye_core::telemetry::{EventKind, Mode, Sample};

/// Times (s) of the events `f` picks.
fn times(f: &Flight, pick: impl Fn(&EventKind) -> bool) -> Vec<f64> {
    f.report
        .events
        .iter()
        .filter(|e| pick(&e.kind))
        .map(|e| e.t)
        .collect()
}

fn landed_messages(f: &Flight) -> Vec<String> {
    f.report
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Info { message } if message.starts_with("landed") => Some(message.clone()),
            _ => None,
        })
        .collect()
}

fn modes(samples: &[Sample]) -> Vec<Mode> {
    let mut m: Vec<Mode> = samples.iter().map(|s| s.mode).collect();
    m.dedup();
    m
}

/// Landed one step after the contact, on the contact switch, with the
/// motors cut in the last sample.
fn assert_landed_on_the_switch(f: &Flight) {
    assert_eq!(
        f.report.outcome,
        Outcome::Completed,
        "{}",
        f.report.summary()
    );
    let touchdowns = times(f, |k| matches!(k, EventKind::Touchdown { .. }));
    assert_eq!(touchdowns.len(), 1, "{touchdowns:?}");
    assert_eq!(
        landed_messages(f),
        ["landed: weight on the feet (contact switch)"]
    );
    let landed = times(
        f,
        |k| matches!(k, EventKind::Info { message } if message.starts_with("landed")),
    );
    assert!(
        (landed[0] - touchdowns[0] - 0.02).abs() < 1e-9,
        "{landed:?} {touchdowns:?}"
    );
    let last = f.samples.last().unwrap();
    assert!(last.on_ground && last.mode == Mode::Ground);
    assert_eq!(last.cmd, Actuators::default());
    assert_eq!(modes(&f.samples)[1..], [Mode::Landing, Mode::Ground]);
}

#[test]
fn a_land_phase_ends_on_the_land_detector() {
    let src = format!(
        "duration = 60\n{}{}[[phases]]\nkind = \"land\"\n",
        hover_at(-4.0),
        hold(2.0, -4.0)
    );
    let f = fly_text(&src);
    assert_landed_on_the_switch(&f);
    let td = f.report.touchdowns[0];
    assert!((0.7..0.9).contains(&td), "touchdown at {td} m/s");
}

#[test]
fn the_land_command_ends_on_the_land_detector() {
    let src = format!(
        "duration = 60\n{}{}[[inputs]]\nt = 1.0\ncommand = \"land\"\n",
        hover_at(-4.0),
        hold(50.0, -4.0)
    );
    let f = fly_text(&src);
    assert_landed_on_the_switch(&f);
}

#[test]
fn a_user_command_in_a_land_phase_hands_the_cascade_back() {
    // The user moves the setpoint 2 s into the descent: the landing is
    // abandoned, the VTOL cascade holds the setpoint (no touchdown) until
    // the duration cap.
    let src = format!(
        "duration = 20\n{}{}[[phases]]\nkind = \"land\"\n\
         [[inputs]]\nt = 3.0\ncommand = \"move\"\nnorth_m = 1.0\n",
        hover_at(-4.0),
        hold(1.0, -4.0)
    );
    let f = fly_text(&src);
    assert_eq!(f.report.outcome, Outcome::TimedOut);
    assert!(f.report.touchdowns.is_empty(), "{:?}", f.report.touchdowns);
    assert!(landed_messages(&f).is_empty());
    assert_eq!(modes(&f.samples)[1..], [Mode::Landing, Mode::Vtol]);
    let last = f.samples.last().unwrap();
    assert!(
        last.state.p_ned.z < -1.5 && (last.state.p_ned.x - 1.0).abs() < 0.3,
        "{:?}",
        last.state.p_ned
    );
}
