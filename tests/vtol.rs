//! Closed-loop VTOL checks on the full non-linear model.

mod common;

use common::flight::{fly, fly_file, Flight};
use common::text::{hold, hover_at};
use common::{mission_file, mission_str};
use vskye_core::frames::{quat_from_vertical, VerticalEuler};
use vskye_core::mission::{GainSet, Gains};
use vskye_core::sim::Outcome;
use vskye_core::telemetry::{Mode, Sample};

/// Hover at 200 m for 60 s, holding the point, after a kick of the attitude.
fn fly_kicked(gains: GainSet, kick: VerticalEuler) -> Vec<Sample> {
    let src = format!(
        "name = \"hover-kick\"\nduration = 60.0\n{}{}",
        hover_at(-200.0),
        hold(60.0, -200.0)
    );
    let mut m = mission_str(&src);
    m.gains = Gains::named(&m.airframe, gains).unwrap();
    m.initial.state.q = quat_from_vertical(kick).into_inner();
    fly(m).samples
}

fn max_dev(samples: &[Sample], from_t: f64) -> f64 {
    samples
        .iter()
        .filter(|s| s.t >= from_t)
        .map(|s| (s.state.p_ned - nalgebra::Vector3::new(0.0, 0.0, -200.0)).norm())
        .fold(0.0, f64::max)
}

#[test]
fn tuned_set_holds_hover_within_1_cm_after_a_2_degree_kick() {
    let two = 2f64.to_radians();
    for kick in [
        VerticalEuler {
            theta_v: two,
            ..Default::default()
        },
        VerticalEuler {
            psi_v: two,
            ..Default::default()
        },
        VerticalEuler {
            phi_v: two,
            theta_v: -two,
            psi_v: two,
        },
    ] {
        let s = fly_kicked(GainSet::Tuned, kick);
        assert_eq!(s.len(), 3001);
        let peak = max_dev(&s, 0.0);
        let late = max_dev(&s, 15.0);
        eprintln!("kick {kick:?}: peak {peak:.4} m, after 15 s {late:.6} m");
        // The kick tilts the thrust 2° for the ~0.3 s the attitude loop needs:
        // the whole excursion stays within 1 cm over the 60 s (measured
        // 0.6-0.9 cm), and after 15 s (the slow x/y integral, Ti 6 s, has
        // done its work) it is back within 0.1 mm.
        assert!(peak < 0.01, "peak deviation {peak} m");
        assert!(late < 1e-4, "deviation after 15 s: {late} m");
        let last = s.last().unwrap();
        assert!(last.vertical.theta_v.abs() < 1e-4 && last.vertical.psi_v.abs() < 1e-4);
        let heading_ref = last.refs.heading.unwrap();
        assert!(
            (last.vertical.phi_v - heading_ref).abs() < 1e-4,
            "heading holds its reference"
        );
    }
}

/// (t, x, y, z) of the authors' schedule.
const SCHEDULE: [(f64, f64, f64, f64); 10] = [
    (0.0, 0.0, 0.0, -200.0),
    (10.0, 2.5, 0.0, -207.5),
    (15.0, 2.5, -2.5, -207.5),
    (25.0, 0.0, -2.5, -207.5),
    (30.0, 0.0, 0.0, -207.5),
    (40.0, -4.0, 0.0, -207.5),
    (45.0, -4.0, 3.25, -207.5),
    (55.0, -4.0, 3.25, -215.0),
    (60.0, 0.0, 3.25, -215.0),
    (65.0, 0.0, 0.0, -215.0),
];

#[test]
fn tuned_set_tracks_the_step_schedule_and_beats_the_published_ise() {
    let mut m = mission_file("vtol-steps.toml");
    m.gains = Gains::named(&m.airframe, GainSet::Tuned).unwrap();
    let Flight {
        samples,
        report: tuned,
    } = fly(m.clone());
    assert_eq!(tuned.outcome, Outcome::Completed);
    // Bounds: each step is reached (within 5 cm) within 5 s — a 4 m step
    // at the ±10° tilt limit takes ≥ 3 s bang-bang — and the overshoot stays
    // under 5 % of the step; between steps the position holds within 5 cm.
    for w in SCHEDULE.windows(2) {
        let (t0, ..) = w[0];
        let (t1, x, y, z) = w[1];
        let _ = t0;
        let end = SCHEDULE
            .iter()
            .map(|s| s.0)
            .find(|&t| t > t1)
            .unwrap_or(97.0);
        let target = nalgebra::Vector3::new(x, y, z);
        let settled = samples
            .iter()
            .filter(|s| s.t >= t1 + 5.0 && s.t < end)
            .map(|s| (s.state.p_ned - target).norm())
            .fold(0.0, f64::max);
        assert!(
            settled < 0.05,
            "step at {t1} s: still {settled} m off 5 s later"
        );
    }
    let p = &tuned.phases[0];
    for v in p
        .variables
        .iter()
        .filter(|v| ["x", "y", "altitude"].contains(&v.name.as_str()))
    {
        assert!(v.overshoot < 5.0, "{} overshoot {} %", v.name, v.overshoot);
        assert!(
            v.settling_time_s.is_some_and(|t| t < 5.0),
            "{} settling {:?}",
            v.name,
            v.settling_time_s
        );
    }
    // The attitude stays under 15°: the 10° reference limit plus the inner
    // loop's overshoot on a saturated reference step (ζ 0.7 with the PID
    // zero gives ~30 %; measured 13.4°).
    let worst = samples
        .iter()
        .map(|s| s.vertical.theta_v.abs().max(s.vertical.psi_v.abs()))
        .fold(0.0, f64::max);
    assert!(
        worst < 15f64.to_radians(),
        "attitude reached {}°",
        worst.to_degrees()
    );

    m.gains = Gains::named(&m.airframe, GainSet::Published).unwrap();
    let published = fly(m).report;
    for name in ["x", "y", "altitude", "theta_v", "psi_v"] {
        let get = |r: &vskye_core::sim::Report| {
            r.phases[0]
                .variables
                .iter()
                .find(|v| v.name == name)
                .unwrap()
                .ise
        };
        let (t, p) = (get(&tuned), get(&published));
        eprintln!("ISE {name}: tuned {t:.4}, published {p:.4}");
        assert!(t < p, "{name}: tuned ISE {t} not below published {p}");
    }
}

#[test]
fn published_set_limit_cycles_in_theta_v() {
    // A 0.5° nudge in still air: the published θ_v loop is linearly unstable
    // inside the x loop (poles +0.40 ± 6.38j) and grows to a bounded limit
    // cycle held by the ±0.6 tilt saturation; the tuned set damps it out.
    let nudge = VerticalEuler {
        theta_v: 0.5f64.to_radians(),
        ..Default::default()
    };
    let amplitude = |s: &[Sample], from: f64| {
        s.iter()
            .filter(|s| s.t >= from)
            .map(|s| s.vertical.theta_v.abs())
            .fold(0.0, f64::max)
    };
    let published = fly_kicked(GainSet::Published, nudge);
    let early = amplitude(&published[..250], 0.0);
    let late = amplitude(&published, 40.0);
    eprintln!(
        "published θ_v: first 5 s {:.2}°, after 40 s {:.2}°",
        early.to_degrees(),
        late.to_degrees()
    );
    assert!(
        late > 10f64.to_radians(),
        "published θ_v amplitude after 40 s only {}°",
        late.to_degrees()
    );
    assert!(
        late > 5.0 * early,
        "the oscillation grew: {} → {}",
        early,
        late
    );
    // Sustained, not diverging: the last 10 s look like the 10 s before.
    let (a, b) = (
        amplitude(&published[2000..2500], 0.0),
        amplitude(&published[2500..], 0.0),
    );
    assert!((a - b).abs() < 0.3 * a, "not a steady cycle: {a} vs {b}");
    // Zero crossings of θ_v in the last 20 s: a period of about 1 s.
    let crossings = published[2000..]
        .windows(2)
        .filter(|w| w[0].vertical.theta_v.signum() != w[1].vertical.theta_v.signum())
        .count();
    assert!(crossings > 10, "only {crossings} zero crossings in 20 s");
    let tuned = fly_kicked(GainSet::Tuned, nudge);
    assert!(amplitude(&tuned, 40.0) < 1e-4);
}

#[test]
fn takes_off_from_the_ground_without_going_below_it() {
    let Flight { samples, report } = fly_file("takeoff.toml");
    assert_eq!(report.outcome, Outcome::Completed, "{}", report.summary());
    assert!(
        samples.iter().all(|s| s.state.p_ned.z <= 0.0),
        "went below the ground"
    );
    assert_eq!(samples[0].mode, Mode::Ground);
    assert!(samples[0].on_ground);
    let lift_off = samples
        .iter()
        .position(|s| !s.on_ground)
        .expect("lifted off");
    assert!(
        samples[lift_off].t < 1.0,
        "lift-off only at {} s",
        samples[lift_off].t
    );
    assert!(samples.iter().any(|s| s.mode == Mode::Takeoff));
    // Hovers at 10 m before the climb, then ends at 200 m.
    let at_10 = samples.iter().find(|s| s.mode == Mode::Vtol).unwrap();
    assert!(
        (at_10.state.p_ned.z + 10.0).abs() < 0.3,
        "{}",
        at_10.state.p_ned.z
    );
    let last = samples.last().unwrap();
    assert!((last.state.p_ned.z + 200.0).abs() < 0.5);
    assert!(
        last.state.p_ned.xy().norm() < 0.05,
        "drifted {:?}",
        last.state.p_ned
    );
    assert!(report.waypoints.iter().all(|w| w.reached_s.is_some()));
}

#[test]
fn tuned_set_is_stable_with_gain_and_phase_margin() {
    use vskye_core::autopilot::vtol::VtolGains;
    use vskye_core::params::Airframe;
    // Gains designed for the nominal airframe, flown on airframes whose
    // control effectiveness is halved or doubled (inertias ×2 / ×0.5: gain
    // margin ≥ 2 in every attitude loop) and with 30 ms first-order servo and
    // motor lags (phase margin: ~14° at the 8 rad/s loops).
    let nominal = VtolGains::tuned(&Airframe::default());
    let base = Airframe::default();
    let variants = [
        (
            "inertia ×2",
            Airframe {
                ixx: base.ixx * 2.0,
                iyy: base.iyy * 2.0,
                izz: base.izz * 2.0,
                ..base.clone()
            },
        ),
        (
            "inertia ×0.5",
            Airframe {
                ixx: base.ixx * 0.5,
                iyy: base.iyy * 0.5,
                izz: base.izz * 0.5,
                ..base.clone()
            },
        ),
        (
            "30 ms lags",
            Airframe {
                servo_tau_s: 0.03,
                motor_tau_s: 0.03,
                ..base.clone()
            },
        ),
    ];
    for (name, af) in variants {
        let mut m = mission_file("vtol-steps.toml");
        m.airframe = af;
        m.gains.vtol = nominal.clone();
        let Flight { samples, report: r } = fly(m);
        assert_eq!(r.outcome, Outcome::Completed, "{name}");
        // Still settles at the end of the schedule, attitude quiet.
        let last_10 = &samples[samples.len() - 500..];
        let dev = last_10
            .iter()
            .map(|s| (s.state.p_ned - nalgebra::Vector3::new(0.0, 0.0, -215.0)).norm())
            .fold(0.0, f64::max);
        let att = last_10
            .iter()
            .map(|s| s.vertical.theta_v.abs().max(s.vertical.psi_v.abs()))
            .fold(0.0, f64::max);
        eprintln!(
            "{name}: final 10 s deviation {dev:.4} m, attitude {:.3}°",
            att.to_degrees()
        );
        assert!(
            dev < 0.02 && att < 0.2f64.to_radians(),
            "{name}: dev {dev} m, attitude {att} rad"
        );
    }
}

#[test]
fn tuned_set_holds_the_schedule_in_a_steady_wind() {
    // 2 m/s from the west-south-west: the x/y integrals trim out the lean.
    let Flight { samples, report } = fly_file("vtol-steps-windy.toml");
    assert_eq!(report.outcome, Outcome::Completed);
    let last_10 = &samples[samples.len() - 500..];
    let dev = last_10
        .iter()
        .map(|s| (s.state.p_ned - nalgebra::Vector3::new(0.0, 0.0, -215.0)).norm())
        .fold(0.0, f64::max);
    assert!(dev < 0.01, "steady offset {dev} m in wind");
    // It really leans into the wind: ~3° of steady tilt.
    let tilt = last_10.last().unwrap().vertical;
    assert!(
        tilt.theta_v.hypot(tilt.psi_v) > 1f64.to_radians(),
        "{tilt:?}"
    );
}
