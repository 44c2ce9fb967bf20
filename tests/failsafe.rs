//! Fault detection and failsafes in whole flights (issue 21): the cycle of
//! `missions/windy-cycle.toml` on sensors in a 4 m/s wind with light
//! turbulence, seeds 1 and 2, each fault injected where it can hit; the
//! autopilot must notice it from what it measures within the stated time,
//! take the stated failsafe and, where the aircraft can fly on, finish the
//! cycle and land within 8 m of the pad.

mod common;

use common::flight::{fly, Flight};
use std::thread;
use vskye_core::autopilot::failsafe::{Detected, Failsafe};
use vskye_core::faults::Side;
use vskye_core::mission::Mission;
use vskye_core::sim::Outcome;
use vskye_core::telemetry::EventKind;

/// The windy cycle on sensors, its 8 m/s wind replaced by 4 m/s from the
/// same bearing (light turbulence kept), with `seed` and `extra` appended.
fn cycle_text(seed: u64, extra: &str) -> String {
    let text = common::mission_text("windy-cycle.toml")
        .replace(
            "velocity_ned = [-4.0, 6.928, 0.0]",
            "velocity_ned = [-2.0, 3.464, 0.0]",
        )
        .replace("[initial]", "[sensors]\nenabled = true\n\n[initial]");
    assert!(
        text.contains("[-2.0, 3.464, 0.0]"),
        "the cycle's wind moved"
    );
    format!("seed = {seed}\n{text}\n{extra}")
}

fn cycle(seed: u64, extra: &str) -> Mission {
    common::mission_str(&cycle_text(seed, extra))
}

/// The cycle flown with seeds 1 and 2 in parallel.
fn both_seeds(extra: &str) -> Vec<Flight> {
    let missions: Vec<_> = [1, 2].into_iter().map(|s| cycle(s, extra)).collect();
    thread::scope(|s| {
        let hs: Vec<_> = missions
            .into_iter()
            .map(|m| s.spawn(move || fly(m)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// The detections of a flight: (time, what, side, value, failsafe, cleared).
type Det = (f64, Detected, Option<Side>, Option<f64>, Failsafe, bool);

fn detections(f: &Flight) -> Vec<Det> {
    f.report
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::FaultDetected { detection: d } => {
                Some((e.t, d.detected, d.side, d.value, d.failsafe, d.cleared))
            }
            _ => None,
        })
        .collect()
}

/// The flight completed the mission and stopped within 8 m of the pad.
fn completed_on_the_pad(f: &Flight, what: &str) {
    assert_eq!(f.report.outcome, Outcome::Completed, "{what}");
    let last = f.samples.last().unwrap();
    let d = last.state.p_ned.xy().norm();
    assert!(d < 8.0, "{what}: landed {d:.2} m from the pad");
    assert!(last.on_ground, "{what}");
}

fn fault(t_s: f64, kind: &str, keys: &str) -> String {
    format!("[[faults]]\nt_s = {t_s}\nkind = \"{kind}\"\n{keys}\n")
}

#[test]
fn a_clean_cycle_detects_nothing() {
    for f in both_seeds("") {
        assert_eq!(detections(&f), vec![]);
        completed_on_the_pad(&f, "clean");
    }
}

#[test]
fn gnss_lost_30_s_in_hover_is_held_on_baro_and_the_cycle_resumes() {
    for f in both_seeds(&fault(32.0, "gnss_loss", "duration_s = 30.0")) {
        // The GNSS detections; after 30 s on the gyros alone the heading
        // may also be found off the field (a magnetic detection, whose
        // failsafe only stops fusing the magnetometer for a while).
        let all = detections(&f);
        let d: Vec<_> = all
            .iter()
            .filter(|d| d.1 == Detected::GnssLost)
            .copied()
            .collect();
        assert_eq!(d.len(), 2, "{all:?}");
        assert!(
            all.iter()
                .all(|d| matches!(d.1, Detected::GnssLost | Detected::MagDisturbance)),
            "{all:?}"
        );
        // No fix for 1 s (fixes at 5 Hz, the last one before 32 s).
        let (t, what, _, _, fs, cleared) = d[0];
        assert_eq!(
            (what, fs, cleared),
            (Detected::GnssLost, Failsafe::HoldOnBaro, false)
        );
        assert!((32.0..=33.2).contains(&t), "{t}");
        // The first fix after the loss ends it.
        let (t, what, _, _, fs, cleared) = d[1];
        assert_eq!(
            (what, fs, cleared),
            (Detected::GnssLost, Failsafe::Resume, true)
        );
        assert!((62.0..=62.3).contains(&t), "{t}");
        // Held: no transition while lost.
        let transition = f
            .samples
            .iter()
            .find(|s| s.mode == vskye_core::telemetry::Mode::Transition)
            .unwrap();
        assert!(transition.t > 62.0, "{}", transition.t);
        completed_on_the_pad(&f, "gnss hover");
    }
}

#[test]
fn a_blocked_pitot_mid_cruise_is_found_frozen_and_flown_on_a_synthetic_airspeed() {
    for f in both_seeds(&fault(120.0, "pitot_blocked", "")) {
        let d = detections(&f);
        assert_eq!(d.len(), 1, "{d:?}");
        let (t, what, _, _, fs, _) = d[0];
        assert_eq!(
            (what, fs),
            (Detected::PitotBlocked, Failsafe::SyntheticAirspeed)
        );
        // 0.5 s of identical readings.
        assert!((120.4..=120.6).contains(&t), "{t}");
        completed_on_the_pad(&f, "pitot");
    }
}

/// The cycle with its duration cap at `cap_s` (the flights below end
/// 20 s after their fault).
fn capped(seed: u64, cap_s: f64, extra: &str) -> Mission {
    let text = cycle_text(seed, extra);
    assert!(text.contains("duration = 600"), "the cycle's cap moved");
    common::mission_str(&text.replace("duration = 600", &format!("duration = {cap_s}")))
}

#[test]
fn a_5_m_baro_step_in_hover_or_cruise_is_taken_off_at_once_and_the_height_stays() {
    // Hover at 32 s, cruise at 100 s; each against the same flight
    // without the fault, identical up to the step.
    let missions: Vec<Mission> = [32.0, 100.0]
        .into_iter()
        .flat_map(|t0| {
            [
                capped(1, t0 + 20.0, ""),
                capped(1, t0 + 20.0, &fault(t0, "baro_step", "value = 5.0")),
            ]
        })
        .collect();
    let flights: Vec<Flight> = thread::scope(|s| {
        let hs: Vec<_> = missions
            .into_iter()
            .map(|m| s.spawn(move || fly(m)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (pair, t0) in flights.chunks(2).zip([32.0, 100.0]) {
        let (clean, faulty) = (&pair[0], &pair[1]);
        let d = detections(faulty);
        assert_eq!(d.len(), 1, "{t0}: {d:?}");
        let (t, what, _, value, fs, _) = d[0];
        assert_eq!((what, fs), (Detected::BaroStep, Failsafe::Rebias), "{t0}");
        // The first baro sample of the step (50 Hz).
        assert!(t >= t0 && t - t0 <= 0.05, "{t0}: {t}");
        assert!((value.unwrap() - 5.0).abs() < 0.5, "{t0}: {value:?}");
        // The true height over the 20 s after the step: within 0.5 m of
        // the flight without it (unrebiased, the loop would fly 5 m lower).
        let worst = clean
            .samples
            .iter()
            .zip(&faulty.samples)
            .filter(|(a, _)| a.t >= t0)
            .map(|(a, b)| (a.state.p_ned.z - b.state.p_ned.z).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 0.5, "{t0}: the height moved {worst:.3} m");
        assert!(faulty.samples.last().unwrap().t >= t0 + 19.9);
    }
}

#[test]
fn gnss_lost_in_the_landing_lands_where_it_is() {
    // Seed 1 is landing at 245 s; seed 2 still in the hover over the pad,
    // which holds until the fixes return. Before the tilt was held on the
    // gyros seed 1 followed its own lean for the wind off to 251 m.
    for (seed, f) in
        [1, 2]
            .into_iter()
            .zip(both_seeds(&fault(245.0, "gnss_loss", "duration_s = 30.0")))
    {
        let d = detections(&f);
        let (t, what, _, _, fs, _) = d[0];
        assert_eq!((what, fs), (Detected::GnssLost, Failsafe::HoldOnBaro));
        assert!((245.0..=246.2).contains(&t), "{t}");
        assert_eq!(f.report.outcome, Outcome::Completed, "seed {seed}");
        let last = f.samples.last().unwrap();
        let off = last.state.p_ned.xy().norm();
        // Measured 17.3 / 3.3 m: the drift a held attitude leaves in 20 s
        // of light turbulence without a position.
        assert!(off < 20.0, "seed {seed}: landed {off:.1} m from the pad");
        assert!(last.on_ground, "seed {seed}");
    }
}

#[test]
fn a_motor_at_70_percent_from_the_hover_or_the_cruise_is_measured_and_compensated() {
    for (t0, side, within) in [(35.0, "right", 6.0), (100.0, "left", 4.0)] {
        let keys = format!("side = \"{side}\"\nvalue = 0.7");
        for f in both_seeds(&fault(t0, "motor_degraded", &keys)) {
            let d = detections(&f);
            assert_eq!(d.len(), 1, "{t0}: {d:?}");
            let (t, what, s, value, fs, _) = d[0];
            assert_eq!((what, fs), (Detected::WeakMotor, Failsafe::Compensate));
            let side = if side == "right" {
                Side::Right
            } else {
                Side::Left
            };
            assert_eq!(s, Some(side));
            assert!(t > t0 && t - t0 <= within, "{t0}: {t}");
            let v = value.unwrap();
            assert!((v - 0.7).abs() < 0.05, "{t0}: fraction {v}");
            completed_on_the_pad(&f, "weak motor");
        }
    }
}

#[test]
fn a_30_degree_magnetic_disturbance_is_ignored_while_it_lasts() {
    for t0 in [32.0, 100.0] {
        for f in both_seeds(&fault(
            t0,
            "mag_disturbance",
            "value = 30.0\nduration_s = 20.0",
        )) {
            let d = detections(&f);
            assert_eq!(d.len(), 2, "{t0}: {d:?}");
            let (t, what, _, value, fs, _) = d[0];
            assert_eq!((what, fs), (Detected::MagDisturbance, Failsafe::MagIgnored));
            assert!(t > t0 && t - t0 <= 1.0, "{t}");
            assert!(value.unwrap().abs() > 20.0, "{value:?}");
            let (t, _, _, _, fs, cleared) = d[1];
            assert_eq!((fs, cleared), (Failsafe::Resume, true));
            assert!(t > t0 + 20.0 && t <= t0 + 24.0, "{t}");
            completed_on_the_pad(&f, "mag");
        }
    }
}

#[test]
fn a_motor_out_in_hover_is_found_within_a_third_of_a_second_and_both_motors_are_cut() {
    let f = fly(cycle(1, &fault(35.0, "motor_out", "side = \"right\"")));
    let d = detections(&f);
    let (t, what, side, _, fs, _) = d[0];
    assert_eq!(
        (what, side, fs),
        (Detected::MotorOut, Some(Side::Right), Failsafe::CutMotors)
    );
    assert!(t > 35.0 && t - 35.0 <= 0.3, "{t}");
    // Cut from the detection on, to the end of the flight, and every
    // sample finite (the CSV writes exactly these fields).
    for s in f.samples.iter().filter(|s| s.t > t + 1e-9) {
        assert_eq!((s.cmd.delta_r, s.cmd.delta_l), (0.0, 0.0), "{}", s.t);
    }
    assert!(f.samples.iter().all(|s| s.state.is_finite()
        && [s.cmd.delta_r, s.cmd.delta_l, s.cmd.lambda_r, s.cmd.lambda_l]
            .iter()
            .all(|x| x.is_finite())));
    // A bi-rotor on one rotor has no attitude control: it falls.
    assert_eq!(f.report.outcome, Outcome::Crashed);
    assert!(f.samples.last().unwrap().t < 45.0);
}

#[test]
fn gnss_lost_60_s_in_cruise_is_dead_reckoned_and_the_cycle_resumes() {
    for f in both_seeds(&fault(80.0, "gnss_loss", "duration_s = 60.0")) {
        let all = detections(&f);
        let d: Vec<_> = all
            .iter()
            .filter(|d| d.1 == Detected::GnssLost)
            .copied()
            .collect();
        assert_eq!(d.len(), 2, "{all:?}");
        let (t, what, _, _, fs, cleared) = d[0];
        assert_eq!(
            (what, fs, cleared),
            (Detected::GnssLost, Failsafe::DeadReckon, false)
        );
        assert!((80.0..=81.2).contains(&t), "{t}");
        // The first fix after the loss ends it: the mission resumes.
        let (t, _, _, _, fs, cleared) = d[1];
        assert_eq!((fs, cleared), (Failsafe::Resume, true));
        assert!((140.0..=140.3).contains(&t), "{t}");
        completed_on_the_pad(&f, "gnss cruise");
    }
}

#[test]
fn a_baro_step_and_a_servo_offset_in_cruise_are_reported() {
    let missions = [
        cycle(1, &fault(100.0, "baro_step", "value = 8.0")),
        cycle(
            1,
            &fault(100.0, "servo_offset", "side = \"right\"\nvalue = 5.0"),
        ),
    ];
    let flights: Vec<_> = thread::scope(|s| {
        let hs: Vec<_> = missions
            .into_iter()
            .map(|m| s.spawn(move || fly(m)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let (t, what, _, value, fs, _) = detections(&flights[0])[0];
    assert_eq!((what, fs), (Detected::BaroStep, Failsafe::Rebias));
    // At the step's first sample (50 Hz), the jump as the sample shows it.
    assert!(t >= 100.0 && t - 100.0 <= 0.05, "{t}");
    assert!((value.unwrap() - 8.0).abs() < 0.5, "{value:?}");
    completed_on_the_pad(&flights[0], "baro");
    let (t, what, _, value, fs, _) = detections(&flights[1])[0];
    assert_eq!((what, fs), (Detected::ServoFault, Failsafe::FlyOn));
    assert!(t > 100.0 && t - 100.0 <= 10.0, "{t}");
    // The loops hold the two tilts about 5° apart to make up for it.
    assert!((value.unwrap().abs() - 5.0).abs() < 1.5, "{value:?}");
    completed_on_the_pad(&flights[1], "servo");
}

#[test]
fn bad_failsafe_parameters_are_located_errors() {
    let e = Mission::from_toml(
        &cycle_text(1, "[controller.failsafe]\nweak_motor_ratio = 1.5\n"),
        "m.toml",
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("controller.failsafe.weak_motor_ratio"), "{e}");
    let e = Mission::from_toml(
        &cycle_text(1, "[controller.failsafe]\ngnss_timeout = 1.0\n"),
        "m.toml",
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("gnss_timeout"), "{e}");
    // Off: the faults are flown as before detection existed.
    let f = fly(cycle(
        1,
        &format!(
            "[controller.failsafe]\nenabled = false\n{}",
            fault(120.0, "pitot_blocked", "")
        ),
    ));
    assert!(detections(&f).is_empty());
}
