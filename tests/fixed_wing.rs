//! Fixed-wing flight, the transition and the paper's complete mission.

mod common;

use common::flight::{fly, fly_text, Flight};
use common::mission_file;
use vskye_core::frames::wrap_pi;
use vskye_core::mission::{Phase, TransitionStrategy};
use vskye_core::sim::{Outcome, Report};
use vskye_core::telemetry::{Mode, Sample};

#[test]
fn trim_at_15_m_s_matches_section_3() {
    let t = vskye_core::trim::level_trim(&vskye_core::params::Airframe::default(), 15.0).unwrap();
    // §3 quotes α 2.67°, λ −0.150 rad, δ 0.0749: within half a unit of the
    // last quoted digit.
    assert!(
        (t.alpha_rad.to_degrees() - 2.67).abs() < 0.005,
        "α {}",
        t.alpha_rad.to_degrees()
    );
    assert!((t.lambda_rad + 0.150).abs() < 0.0005, "λ {}", t.lambda_rad);
    assert!((t.delta - 0.0749).abs() < 0.00005, "δ {}", t.delta);
}

/// Checks every fixed-wing target of the issue on a flown mission.
fn check_fixed_wing_targets(samples: &[Sample], report: &Report) {
    let fw: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.mode == Mode::FixedWing)
        .collect();
    assert!(!fw.is_empty());
    let t0 = fw[0].t;
    // "Once settled": 10 s after the hand-over from the transition.
    for s in fw.iter().filter(|s| s.t > t0 + 10.0) {
        assert!(
            (-s.state.p_ned.z - 200.0).abs() <= 5.0,
            "altitude {} at {} s",
            -s.state.p_ned.z,
            s.t
        );
        let v_ref = s.refs.airspeed.unwrap();
        assert!(
            (s.airspeed - v_ref).abs() <= 1.5,
            "airspeed {} vs {v_ref} at {} s",
            s.airspeed,
            s.t
        );
    }
    // α never past stall (10°) in fixed wing.
    let alpha_max = fw.iter().map(|s| s.alpha.abs()).fold(0.0, f64::max);
    assert!(
        alpha_max < 10f64.to_radians(),
        "α reached {}°",
        alpha_max.to_degrees()
    );
    // Every 90° bearing change completed (course within 5° of the new leg) in under 10 s.
    let turns: Vec<f64> = report
        .waypoints
        .iter()
        .filter_map(|w| w.turn_s)
        .filter(|&t| t > 0.5)
        .collect();
    assert!(turns.len() >= 3, "turns timed: {turns:?}");
    for t in &turns {
        assert!(*t < 10.0, "a bearing change took {t} s");
    }
}

#[test]
fn the_complete_paper_mission_meets_every_target() {
    let m = mission_file("paper.toml");
    let Flight { samples, report } = fly(m);
    assert_eq!(report.outcome, Outcome::Completed, "{}", report.summary());
    assert!(report.waypoints.iter().all(|w| w.reached_s.is_some()));
    // The modes in order, each once.
    let mut modes: Vec<Mode> = samples.iter().map(|s| s.mode).collect();
    modes.dedup();
    assert_eq!(
        modes,
        [
            Mode::Ground,
            Mode::Takeoff,
            Mode::Vtol,
            Mode::Transition,
            Mode::FixedWing
        ]
    );
    // No ground contact after take-off.
    let lift = samples.iter().position(|s| !s.on_ground).unwrap();
    assert!(samples[lift..]
        .iter()
        .all(|s| !s.on_ground && s.state.p_ned.z < -5.0 || s.t < 10.0));
    assert!(report.touchdowns.is_empty());
    // The transition: ≤ 5 m lost, level within 4 s, ≤ 1 m sideways.
    let tr = &report.transitions[0];
    assert!(tr.altitude_loss_m <= 5.0, "{tr:?}");
    assert!(tr.duration_s.unwrap() <= 4.0, "{tr:?}");
    assert!(tr.lateral_deviation_m <= 1.0, "{tr:?}");
    check_fixed_wing_targets(&samples, &report);
    // VTOL waypoints end at (50, 50, 200) and the transition starts there.
    let start = samples.iter().find(|s| s.mode == Mode::Transition).unwrap();
    assert!((start.state.p_ned - nalgebra::Vector3::new(50.0, 50.0, -200.0)).norm() < 1.0);
    // The CSV references are live in every mode.
    assert!(samples
        .iter()
        .all(|s| s.refs.p_ned.iter().all(|x| x.is_finite())));
}

#[test]
fn the_default_transition_meets_its_targets_with_a_0_3_s_reversal_time() {
    let mut m = mission_file("paper.toml");
    m.airframe.reversal_time_s = 0.3;
    m.design_airframe.reversal_time_s = 0.3;
    let Flight { samples, report } = fly(m);
    assert_eq!(report.outcome, Outcome::Completed, "{}", report.summary());
    let tr = &report.transitions[0];
    eprintln!("with a 0.3 s reversal: {tr:?}");
    assert!(
        tr.altitude_loss_m <= 5.0 && tr.duration_s.unwrap() <= 4.0 && tr.lateral_deviation_m <= 1.0,
        "{tr:?}"
    );
    check_fixed_wing_targets(&samples, &report);
}

#[test]
fn the_paper_transition_runs_and_its_failure_is_reported() {
    // In this model the paper's recipe (fixed-wing loops at once, throttle
    // at its fixed-wing trim) never reaches level flight at 13 m/s. From a
    // clean hover it mushes at α ≈ 8°, ~10 m/s, some 25 m below the start,
    // and the phase times out after 30 s.
    let src = r#"
name = "paper-transition"
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -200.0]
[[phases]]
kind = "transition"
strategy = "paper"
toward_ned = [300.0, 0.0, -200.0]
"#;
    let Flight { samples, report } = fly_text(src);
    assert_eq!(report.outcome, Outcome::TimedOut);
    let tr = &report.transitions[0];
    eprintln!("paper transition from hover: {tr:?}");
    assert!(tr.completed_s.is_none());
    assert!(
        tr.altitude_loss_m > 15.0 && tr.altitude_loss_m < 40.0,
        "{tr:?}"
    );
    assert!(report
        .events
        .iter()
        .any(|e| e.to_string().contains("FAILED")));
    assert!(!report.phases[0].completed);
    let last = samples.last().unwrap();
    assert!(
        last.state.p_ned.z < -150.0 && last.airspeed < 13.0,
        "{} m, {} m/s",
        last.state.p_ned.z,
        last.airspeed
    );

    // After the paper mission's VTOL legs (small residual rates and tilts
    // at the hand-over) the same recipe tumbles and flies into the ground:
    // the failure is reported as a crash, not hidden.
    let mut m = mission_file("paper.toml");
    for p in &mut m.phases {
        if let Phase::Transition { strategy, .. } = &mut p.phase {
            *strategy = TransitionStrategy::Paper;
        }
    }
    let Flight { report, .. } = fly(m);
    assert_ne!(report.outcome, Outcome::Completed);
    assert!(report.transitions[0].completed_s.is_none());
    assert!(report.transitions[0].altitude_loss_m > 15.0);
    assert!(report
        .waypoints
        .iter()
        .filter(|w| w.phase == 3)
        .all(|w| w.reached_s.is_none()));
    eprintln!(
        "paper transition in the mission: {:?}, {:?}",
        report.outcome, report.crash
    );
}

#[test]
fn a_90_degree_bearing_change_from_level_flight() {
    let src = r#"
name = "turn"
[initial]
kind = "level"
position_ned = [0.0, 0.0, -200.0]
airspeed_m_s = 15.0
heading_deg = 0.0
[[phases]]
kind = "fixed_wing"
waypoints = [
  { position_ned = [300.0, 0.0, -200.0] },
  { position_ned = [300.0, 600.0, -200.0] },
]
"#;
    let Flight { samples, report } = fly_text(src);
    assert_eq!(report.outcome, Outcome::Completed, "{}", report.summary());
    let turn = report.waypoints[1].turn_s.unwrap();
    assert!(turn < 10.0, "turn took {turn} s");
    for s in &samples {
        assert!(
            (-s.state.p_ned.z - 200.0).abs() < 5.0
                && (s.airspeed - 15.0).abs() < 1.5
                && s.alpha.abs() < 10f64.to_radians()
        );
    }
    // After the turn the course holds east.
    let last = samples.last().unwrap();
    assert!(
        wrap_pi(last.v_ned.y.atan2(last.v_ned.x) - std::f64::consts::FRAC_PI_2).abs()
            < 5f64.to_radians()
    );
}

#[test]
fn the_committed_tuned_gains_are_what_the_design_gives() {
    // `vskye-viz tune > assets/controller-tuned.toml` regenerates the file;
    // this fails when the design changed and the file was not regenerated.
    let af = vskye_core::params::Airframe::default();
    let fresh: toml::Table = vskye_core::sim::tuned_controller_toml(&af)
        .unwrap()
        .parse()
        .unwrap();
    let path = common::repo().join("assets/controller-tuned.toml");
    let committed: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
    fn close(a: &toml::Value, b: &toml::Value, at: &str) {
        match (a, b) {
            (toml::Value::Table(x), toml::Value::Table(y)) => {
                assert_eq!(
                    x.keys().collect::<Vec<_>>(),
                    y.keys().collect::<Vec<_>>(),
                    "keys at {at}"
                );
                for (k, v) in x {
                    close(v, &y[k], &format!("{at}.{k}"));
                }
            }
            (toml::Value::Float(x), toml::Value::Float(y)) => {
                assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{at}: {x} vs {y}")
            }
            _ => assert_eq!(a, b, "{at}"),
        }
    }
    close(
        &toml::Value::Table(fresh),
        &toml::Value::Table(committed.clone()),
        "",
    );
    // Pasted into a mission, the file flies exactly the default flight.
    let mut pinned = mission_file("paper.toml");
    let c = committed["controller"].as_table().unwrap();
    pinned.gains = vskye_core::mission::Gains::resolve(
        &pinned.airframe,
        vskye_core::mission::GainSet::Tuned,
        c["vtol"].as_table(),
        c["fixed_wing"].as_table(),
    )
    .unwrap();
    pinned.duration_s = Some(200.0);
    let mut default = mission_file("paper.toml");
    default.duration_s = Some(200.0);
    let Flight { samples: a, .. } = fly(pinned);
    let Flight { samples: b, .. } = fly(default);
    assert_eq!(a.len(), b.len());
    assert!(a.iter().zip(&b).all(|(x, y)| x.state == y.state));
}

#[test]
fn back_transition_then_land_beyond_the_paper() {
    let src = r#"
name = "there-and-back"
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -100.0]
[[phases]]
kind = "transition"
toward_ned = [300.0, 0.0, -100.0]
[[phases]]
kind = "fixed_wing"
waypoints = [ { position_ned = [400.0, 0.0, -100.0] } ]
[[phases]]
kind = "back_transition"
[[phases]]
kind = "vtol"
speed_m_s = 3.0
waypoints = [ { position_ned = [380.0, 0.0, -10.0], hold_s = 2.0 } ]
[[phases]]
kind = "land"
"#;
    let Flight { samples, report } = fly_text(src);
    assert_eq!(report.outcome, Outcome::Completed, "{}", report.summary());
    let mut modes: Vec<Mode> = samples.iter().map(|s| s.mode).collect();
    modes.dedup();
    assert_eq!(
        modes,
        [
            Mode::Transition,
            Mode::FixedWing,
            Mode::BackTransition,
            Mode::Vtol,
            Mode::Landing,
            Mode::Ground
        ]
    );
    let back = report
        .transitions
        .iter()
        .find(|t| t.strategy == "back_transition")
        .unwrap();
    eprintln!("back-transition: {back:?}");
    assert!(
        back.duration_s.unwrap() < 5.0
            && back.altitude_loss_m < 2.0
            && back.lateral_deviation_m < 1.0,
        "{back:?}"
    );
    // Soft touchdown, nose down, and nothing below the ground.
    assert_eq!(report.touchdowns.len(), 1);
    assert!(
        report.touchdowns[0] < 1.0,
        "touchdown at {} m/s",
        report.touchdowns[0]
    );
    assert!(samples.iter().all(|s| s.state.p_ned.z <= 0.0));
    let last = samples.last().unwrap();
    assert!(
        last.on_ground && (last.state.p_ned.xy() - nalgebra::Vector2::new(380.0, 0.0)).norm() < 0.5
    );
}

#[test]
fn fixed_wing_setpoints_step_altitude_bearing_and_airspeed() {
    let src = r#"
name = "fw-steps"
[initial]
kind = "level"
position_ned = [0.0, 0.0, -200.0]
airspeed_m_s = 15.0
[[phases]]
kind = "setpoints"
duration_s = 60.0
steps = [
  { t_s = 0.0, altitude_m = 200.0, bearing_deg = 0.0, airspeed_m_s = 15.0 },
  { t_s = 5.0, altitude_m = 220.0 },
  { t_s = 25.0, bearing_deg = 90.0, airspeed_m_s = 17.0 },
]
"#;
    let Flight { samples, report } = fly_text(src);
    assert_eq!(report.outcome, Outcome::Completed, "{}", report.summary());
    let last = samples.last().unwrap();
    assert!(
        (-last.state.p_ned.z - 220.0).abs() < 1.0,
        "altitude {}",
        -last.state.p_ned.z
    );
    assert!(
        (last.airspeed - 17.0).abs() < 0.5,
        "airspeed {}",
        last.airspeed
    );
    let course = last.v_ned.y.atan2(last.v_ned.x);
    assert!(
        wrap_pi(course - std::f64::consts::FRAC_PI_2).abs() < 3f64.to_radians(),
        "course {}",
        course.to_degrees()
    );
    assert!(samples
        .iter()
        .all(|s| s.alpha.abs() < 10f64.to_radians() && s.mode == Mode::FixedWing));
}

/// A back-transition into a 4 m/s headwind ends in hover with the wing
/// broadside to the wind, which needs ≈ 23° of lean (½ρV²S·C_D90 ≈ 3.5 N
/// against 7.3 N of weight, less the wing's lift at that α). With the
/// default 10° criterion and VTOL tilt limits it cannot finish and times
/// out; with `[controller.back_transition] max_tilt_deg` and the VTOL x
/// limits widened it hovers, and the VTOL cascade holds a point 5 m upwind.
/// The P action alone would stop 0.8 m short (lean / |K_x|, outside the
/// x/y integral's 0.25 m zone); the integral's at-rest rule brings it in.
#[test]
fn a_back_transition_into_a_headwind_finishes_with_wider_tilt_limits() {
    let target = nalgebra::Vector3::new(0.0, -125.0, -200.0);
    let mission = |extra: &str| {
        let src = format!(
            r#"
name = "headwind"
duration = 80.0
[initial]
kind = "level"
position_ned = [0.0, 0.0, -200.0]
heading_deg = -90.0
airspeed_m_s = 15.0
[wind]
velocity_ned = [0.0, 4.0, 0.0]
[controller.wind]
enabled = false
{extra}
[[phases]]
kind = "fixed_wing"
waypoints = [ {{ position_ned = [0.0, -150.0, -200.0] }} ]
[[phases]]
kind = "back_transition"
timeout_s = 20.0
[[phases]]
kind = "setpoints"
duration_s = 40.0
steps = [ {{ t_s = 0.0, position_ned = [{}, {}, {}] }} ]
"#,
            target.x, target.y, target.z
        );
        vskye_core::mission::Mission::from_toml(&src, "headwind.toml", None)
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let Flight { report: narrow, .. } = fly(mission(""));
    assert_eq!(narrow.outcome, Outcome::TimedOut, "{}", narrow.summary());
    let Flight { samples, report: wide } = fly(mission(
        "[controller.back_transition]\nmax_tilt_deg = 40.0\n[controller.vtol.x]\nmin = -0.7\nmax = 0.7\n",
    ));
    assert_eq!(wide.outcome, Outcome::Completed, "{}", wide.summary());
    let back = wide
        .transitions
        .iter()
        .find(|t| t.strategy == "back_transition")
        .unwrap();
    assert!(
        back.duration_s.is_some_and(|d| d < 15.0) && back.altitude_loss_m < 2.0,
        "{back:?}"
    );
    // The last 5 s of the hold: steady, leaning into the wind, on the
    // reference although the lean is far more than the P action within
    // 0.25 m gives.
    let k_x =
        vskye_core::autopilot::vtol::VtolGains::tuned(&vskye_core::params::Airframe::default())
            .x
            .kc
            .abs();
    let end = samples.last().unwrap().t;
    let tail: Vec<&Sample> = samples.iter().filter(|s| s.t >= end - 5.0).collect();
    assert!(tail.len() > 200 && tail.iter().all(|s| s.mode == Mode::Vtol));
    for s in &tail {
        let lean = vskye_core::frames::vertical_from_quat(&s.state.attitude()).theta_v;
        let off = (target - s.state.p_ned).norm();
        assert!(
            (15f64.to_radians()..30f64.to_radians()).contains(&lean.abs()),
            "t {}: lean {:.1}°",
            s.t,
            lean.to_degrees()
        );
        assert!(lean.abs() / k_x > 0.7, "the P action alone would hold it");
        assert!(off < 0.05, "t {}: {off} m off, lean {lean} rad", s.t);
        assert!(s.state.v_ned().norm() < 0.05, "t {}: drifting", s.t);
    }
}

/// Where the pole placement has no ISA PID (the aerodynamic centre 16 mm
/// behind the CG: the pitch short period, ≈ 12 rad/s, is stiffer than the
/// 10 rad/s target), the design places the pitch pair faster than the
/// airframe (`place_pid_or_faster`) and the paper mission flies on it.
#[test]
fn the_fallback_design_flies_the_paper_mission_with_the_centre_16_mm_aft() {
    use vskye_core::autopilot::fixed_wing::{FixedWingGains, FwDesignSpec};
    let paper = common::mission_text("paper.toml");
    let src = paper.replace(
        "[controller]\n",
        "[airframe]\nx_ac_m = 0.016\n\n[controller]\n",
    );
    let m = common::mission_str(&src);
    assert_eq!(m.design_airframe.x_ac_m, 0.016);
    let spec = FwDesignSpec::default();
    let (gains, design) = FixedWingGains::design(&m.design_airframe, &spec).unwrap();
    let (w, z, a) = design.placed[0];
    assert!(
        w > 1.5 * 12.0 && (z, a) == (spec.pitch.1, spec.pitch.2),
        "{w}"
    );
    assert_eq!(design.placed[1..], [spec.roll, spec.yaw]);
    assert_eq!(m.gains.fixed_wing.as_ref().ok(), Some(&gains));
    // The nominal airframe keeps the spec's placement.
    let nominal = FixedWingGains::design(&Default::default(), &spec)
        .unwrap()
        .1;
    assert_eq!(nominal.placed, [spec.pitch, spec.roll, spec.yaw]);

    let Flight { samples, report } = fly(m);
    assert_eq!(report.outcome, Outcome::Completed, "{}", report.summary());
    assert!(report.waypoints.iter().all(|w| w.reached_s.is_some()));
    let tr = &report.transitions[0];
    assert!(
        tr.altitude_loss_m <= 5.0 && tr.duration_s.unwrap() <= 4.0,
        "{tr:?}"
    );
    check_fixed_wing_targets(&samples, &report);
}
