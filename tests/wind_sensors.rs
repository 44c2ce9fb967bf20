//! Issue 20: the whole cycle of `missions/windy-cycle.toml` flown on
//! sensors (`[sensors] enabled = true`) by the default autopilot (the
//! mission's `[controller.wind]` table removed: the wind laws are the
//! default), in 8 m/s of mean wind from 8 directions with Dryden
//! turbulence, seeds 1 and 2.

mod common;

use common::flight::{fly as fly_to_end, Flight};
use common::text::edit;
use vskye_core::detection::Detected;
use vskye_core::mission::Mission;
use vskye_core::sim::Outcome;
use vskye_core::telemetry::{EventKind, Mode};

/// The shipped cycle with `speed` m/s from `from_deg`, turbulence
/// `level`, `seed`, on sensors (the default GNSS receiver, or an RTK one),
/// with no `[controller.wind]` and no `[estimator]` table (the default
/// navigation filter models the receiver's position error).
fn cycle(speed: f64, from_deg: f64, level: &str, seed: u64, rtk: bool) -> Mission {
    let src = common::mission_text("windy-cycle.toml");
    // The table and its line, up to the blank line that ends it.
    let start = src
        .find("[controller.wind]")
        .expect("the mission's wind table");
    let len = src[start..].find("\n\n").expect("a blank line after it");
    let table = src[start..start + len].to_string();
    let (s, c) = from_deg.to_radians().sin_cos();
    let wind = format!("velocity_ned = [{}, {}, 0.0]", -speed * c, -speed * s);
    let turbulence = format!("turbulence = \"{level}\"");
    let src = edit(
        &src,
        &[
            (&table, ""),
            ("velocity_ned = [-4.0, 6.928, 0.0]", &wind),
            ("turbulence = \"light\"", &turbulence),
            ("[initial]", "[sensors]\nenabled = true\n\n[initial]"),
        ],
    );
    let src = if rtk {
        edit(
            &src,
            &[("[initial]", "[sensors.gnss]\nkind = \"rtk\"\n\n[initial]")],
        )
    } else {
        src
    };
    assert!(!src.contains("[controller"), "the default autopilot flies");
    let src = format!("seed = {seed}\n{src}");
    Mission::from_toml(&src, "windy-cycle.toml", None).unwrap_or_else(|e| panic!("{e}"))
}

/// One flight's result.
struct Landed {
    what: String,
    outcome: Outcome,
    crashed: bool,
    /// Touch-down speed (m/s), distance from the pad at the end (m).
    td: f64,
    off: f64,
    /// Distance of the autopilot's own position estimate from the pad at
    /// the end (m): where it believes it landed.
    est_off: f64,
    /// The fixed-wing square was flown to its end (no post-transition dive).
    square_done: bool,
    /// When the failsafes declared the pitot blocked (none is: it is
    /// healthy), with the innovation (m/s).
    pitot_alarms: Vec<(f64, Option<f64>)>,
    /// At the end: the estimate's horizontal distance from the truth, and
    /// the receiver's (its last fix against the truth at that fix's
    /// instant) (m).
    est_err: f64,
    rx_err: f64,
}

fn fly(speed: f64, from: f64, level: &str, seed: u64, rtk: bool) -> Landed {
    let Flight { samples, report: r } = fly_to_end(cycle(speed, from, level, seed, rtk));
    let last = samples.last().unwrap();
    let p = last.state.p_ned;
    let est_off = last
        .sensed
        .as_ref()
        .map_or(f64::INFINITY, |e| e.p_ned.xy().norm());
    let est_err = last
        .sensed
        .as_ref()
        .map_or(f64::INFINITY, |e| (e.p_ned - p).xy().norm());
    let rx_err = samples
        .iter()
        .rev()
        .find_map(|s| {
            let e = s.sensed.as_ref()?;
            let (fix, t) = (e.gnss_p_ned?, e.gnss_t_meas_s?);
            let then = samples
                .iter()
                .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))?;
            Some((fix - then.state.p_ned).xy().norm())
        })
        .unwrap_or(f64::INFINITY);
    Landed {
        est_off,
        est_err,
        rx_err,
        what: format!("{speed} m/s from {from}°, {level}, seed {seed}, rtk {rtk}"),
        outcome: r.outcome,
        crashed: r.crash.is_some(),
        td: r.touchdowns.last().copied().unwrap_or(f64::INFINITY),
        off: p.xy().norm(),
        square_done: samples.iter().any(|s| s.mode == Mode::BackTransition),
        pitot_alarms: r
            .events
            .iter()
            .filter_map(|e| match &e.kind {
                EventKind::FaultDetected { detection: d }
                    if d.detected == Detected::PitotBlocked =>
                {
                    Some((e.t, d.value))
                }
                _ => None,
            })
            .collect(),
    }
}

/// The 16 flights (8 directions × seeds 1-2), on two threads, with the
/// default navigation filter.
fn sixteen(speed: f64, level: &str, rtk: bool) -> Vec<Landed> {
    let runs: Vec<(f64, u64)> = (0..8)
        .flat_map(|k| [1, 2].map(|s| (45.0 * k as f64, s)))
        .collect();
    std::thread::scope(|sc| {
        let (a, b) = runs.split_at(8);
        let h: Vec<_> = [a, b]
            .map(|part| {
                sc.spawn(move || {
                    part.iter()
                        .map(|&(f, s)| fly(speed, f, level, s, rtk))
                        .collect::<Vec<_>>()
                })
            })
            .into_iter()
            .collect();
        h.into_iter().flat_map(|h| h.join().unwrap()).collect()
    })
}

#[test]
fn cycle_on_sensors_in_8_m_s_light_turbulence_lands_softly_every_time() {
    // Before issue 20's wind estimate: 9 of 16 on the pad, 5 tipped over
    // at touch-down and 1 dived after the transition (the pitot, judged on
    // the ground velocity, rejected in a crosswind).
    for l in sixteen(8.0, "light", false) {
        assert!(
            l.square_done,
            "{}: no back-transition ({:?})",
            l.what, l.outcome
        );
        assert_eq!(l.outcome, Outcome::Completed, "{}", l.what);
        assert!(!l.crashed, "{}", l.what);
        assert!(l.td <= 1.5, "{}: touch-down at {} m/s", l.what, l.td);
        // Where the autopilot believes it landed: the pad within the 3 m
        // the same cycles meet on the true state (tests/wind.rs). The true
        // miss adds the receiver's own error (the 5 m test below).
        assert!(
            l.est_off <= 3.0,
            "{}: landed {} m from the pad by its own estimate",
            l.what,
            l.est_off
        );
    }
}

/// Per cycle: the receiver's error, the estimate's, and where estimate
/// and truth ended against the pad (m).
fn table(all: &[Landed]) -> Vec<String> {
    all.iter()
        .map(|l| {
            format!(
                "{}: receiver {:.2} m, estimate − truth {:.2} m, estimate to pad {:.2} m, truth to pad {:.2} m",
                l.what, l.rx_err, l.est_err, l.est_off, l.off
            )
        })
        .collect()
}

#[test]
fn cycle_on_sensors_in_8_m_s_light_turbulence_lands_within_5_m_of_the_pad() {
    // The navigation filter integrates the velocity and models the
    // receiver's position wander (crates/core/src/estimator/nav.rs): at
    // touch-down the estimate is 0.08-0.49 m from the truth where the
    // receiver is 2.5-4.9 m off, and the cycles land 0.14-1.54 m from the
    // pad. With the filter on the receiver's position (AP_InertialNav's,
    // `horizontal = "complementary"`) the estimate carried the receiver's
    // error: 2.55-5.52 m from the pad, 13 of 16 within 5 m.
    let all = sixteen(8.0, "light", false);
    let t = table(&all);
    for l in &all {
        assert_eq!(l.outcome, Outcome::Completed, "{}", l.what);
        assert!(
            l.est_err <= 1.0,
            "{}: estimate {} m from the truth\n{t:#?}",
            l.what,
            l.est_err
        );
        assert!(l.off <= 5.0, "{}: {} m from the pad\n{t:#?}", l.what, l.off);
    }
    eprintln!("{t:#?}");
}

#[test]
fn cycle_on_sensors_in_8_m_s_moderate_turbulence_mostly_lands_without_a_crash() {
    // 15 of 16, none crashed. Before the wind laws' transition backstop
    // (`transition_max_wingborne_s`) 13: two transitions flew wing-borne
    // to the 30 s phase limit, γ from the ground velocity swinging ±30-60°
    // in a gusting headwind. Before the pitot gate was scaled by the
    // turbulence the innovation shows (`pitot_innovation_sigmas`), 11 of
    // the 16 declared a live pitot blocked in a long gust, and one of them
    // failed: the synthetic airspeed read 15 m/s at a true 10, and the
    // back-transition braked from there and never settled.
    let all = sixteen(8.0, "moderate", false);
    let alarms: Vec<String> = all
        .iter()
        .filter(|l| !l.pitot_alarms.is_empty())
        .map(|l| format!("{}: {:?}", l.what, l.pitot_alarms))
        .collect();
    assert!(alarms.is_empty(), "pitot declared blocked: {alarms:?}");
    let good: Vec<&Landed> = all
        .iter()
        .filter(|l| l.outcome == Outcome::Completed && !l.crashed)
        .collect();
    let bad: Vec<String> = all
        .iter()
        .filter(|l| l.outcome != Outcome::Completed || l.crashed)
        .map(|l| {
            format!(
                "{}: {:?} crash {} td {:.2} off {:.2} est {:.2}",
                l.what, l.outcome, l.crashed, l.td, l.off, l.est_err
            )
        })
        .collect();
    assert!(good.len() >= 14, "{} of 16; failed: {bad:?}", good.len());
}

#[test]
fn cycle_on_rtk_in_8_m_s_light_turbulence_lands_within_2_m_of_the_pad() {
    // With the position known to centimetres the landing's miss is what
    // the gusts leave of the position hold near the ground: 0.05-1.41 m
    // (seeds 1-8: at most 1.41 m). Before the landing's final descent on
    // the rangefinder (the weathervane on to 0.15 m, 1 m/s over the last
    // 0.5 m) 15 of 16: 2.19 m from 180°, seed 1, a 2.3 m drift downwind in
    // the last 1.5 s at the 20° touch-down lean cap.
    let all = sixteen(8.0, "light", true);
    let misses: Vec<String> = all
        .iter()
        .filter(|l| l.outcome != Outcome::Completed || l.crashed || l.td > 1.5 || l.off > 2.0)
        .map(|l| {
            format!(
                "{}: {:?}, {:.2} m/s, {:.2} m",
                l.what, l.outcome, l.td, l.off
            )
        })
        .collect();
    let offs: Vec<String> = all.iter().map(|l| format!("{:.2}", l.off)).collect();
    assert!(misses.is_empty(), "{misses:#?}\nall misses (m): {offs:?}");
}
