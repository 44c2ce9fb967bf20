//! The fixed-wing cascade on the full model through the public API:
//! the allocation, the pole-placement design, and closed-loop flights
//! (trimmed cruise, turns, steps, crosswind, an upset, a waypoint mission).

mod common;

use nalgebra::{Complex, Vector3};
use vskye_core::autopilot::fixed_wing::*;
use vskye_core::autopilot::{Controller, Refs};
use vskye_core::control::design::{place_pid, PlacedPid};
use vskye_core::control::{mix, Allocator, Estimate, Virtual};
use vskye_core::dynamics::{Plant, State};
use vskye_core::frames::{euler_from_quat, quat_from_euler, wrap_pi};
use vskye_core::params::Airframe;
use vskye_core::trim::{level_trim, TransferFunction, TrimPoint};

/// Physics step and control period of every closed-loop test: 1 ms RK4,
/// control at 50 Hz, actuators held in between.
const DT: f64 = 0.001;
const SUBSTEPS: usize = 20;

/// One logged control sample.
#[derive(Debug, Clone, Copy)]
struct Sample {
    pub t: f64,
    pub state: State,
    pub airspeed: f64,
    pub alpha: f64,
    pub beta: f64,
    pub out: FwOutput,
}

fn trimmed_plant(af: &Airframe, trim: &TrimPoint, altitude: f64) -> Plant {
    Plant::new(
        af.clone(),
        trim.state_at(Vector3::new(0.0, 0.0, -altitude)),
        false,
        trim.actuators,
    )
}

/// Flies `duration` seconds with references from `refs(t)`.
fn fly(
    plant: &mut Plant,
    ctl: &mut FixedWingController,
    duration: f64,
    refs: impl Fn(f64) -> FwRefs,
) -> Vec<Sample> {
    let mut log = Vec::new();
    let steps = (duration / (DT * SUBSTEPS as f64)).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT * SUBSTEPS as f64;
        let m = Estimate::of_plant(plant);
        let step = ctl.update(
            &Refs {
                fw: refs(t),
                ..Default::default()
            },
            &m,
        );
        let out = *step.log.fixed_wing().expect("the fixed-wing loops flew");
        let a = plant.loads().aero;
        log.push(Sample {
            t,
            state: plant.state,
            airspeed: m.airspeed_m_s,
            alpha: a.alpha,
            beta: a.beta,
            out,
        });
        let cmd = mix(&out.u);
        for _ in 0..SUBSTEPS {
            plant.step(&cmd, DT);
        }
        assert!(
            plant.state.is_finite() && !plant.crashed,
            "flight ended at t = {t}"
        );
    }
    log
}

fn setup(af: &Airframe) -> (Plant, FixedWingController, TrimPoint) {
    let trim = level_trim(af, 15.0).unwrap();
    let plant = trimmed_plant(af, &trim, 200.0);
    let gains = FixedWingGains::tuned(af).unwrap();
    let mut ctl = FixedWingController::new(af, &gains, 0.02);
    ctl.preload(&trim.virtual_inputs(), &Estimate::of_plant(&plant));
    (plant, ctl, trim)
}

fn cruise(altitude_m: f64, airspeed_m_s: f64, bearing_rad: f64) -> impl Fn(f64) -> FwRefs {
    move |_| FwRefs {
        altitude_m,
        airspeed_m_s,
        bearing_rad,
    }
}

fn altitude(s: &Sample) -> f64 {
    -s.state.p_ned.z
}

/// Largest |f − target| over the samples at or after `from` (s).
fn max_dev(log: &[Sample], from: f64, target: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    log.iter()
        .filter(|s| s.t >= from)
        .map(|s| (f(s) - target).abs())
        .fold(0.0, f64::max)
}

/// First time after which |f − target| ≤ band until the end of the log.
fn settling_time(
    log: &[Sample],
    target: f64,
    band: f64,
    f: impl Fn(&Sample) -> f64,
) -> Option<f64> {
    let last_out = log.iter().rposition(|s| (f(s) - target).abs() > band);
    match last_out {
        None => Some(0.0),
        Some(i) if i + 1 < log.len() => Some(log[i + 1].t),
        Some(_) => None,
    }
}

/// A gust-like kick on the trimmed state: +0.5 m/s vertical (Δα ≈ 1.9°)
/// and 0.1 rad/s of roll and yaw rate.
fn kicked(plant: &mut Plant) {
    plant.state.v_body.z += 0.5;
    plant.state.w_body += Vector3::new(0.1, 0.0, 0.1);
}

const BEARING_90: f64 = std::f64::consts::FRAC_PI_2;

#[test]
fn allocation_inverts_the_rotor_moments_at_cruise_and_in_hover() {
    let af = Airframe::default();
    let alloc = Allocator::new(&af);
    let trim = level_trim(&af, 15.0).unwrap();
    let h = vskye_core::trim::hover_trim(&af).unwrap();
    for (u0, a_des) in [
        (trim.virtual_inputs(), Vector3::new(2.0, 5.0, -3.0)),
        (h.virtual_inputs(), Vector3::new(10.0, -20.0, 15.0)),
    ] {
        // Newton steps (one per control period in flight): the moment
        // map is smooth, so six steps reach round-off (1e-9 of ~20 rad/s²).
        let mut u = u0;
        for _ in 0..6 {
            u = alloc.allocate(&a_des, u0.u4, &u, 0.03);
        }
        let got = alloc.rotor_accel(&u);
        assert!((got - a_des).norm() < 1e-9, "{got} vs {a_des}");
    }
    // Signs written in the module doc: at cruise +u2 pitches up, +u3
    // rolls left, +u1 yaws right and rolls left.
    let b = alloc.effectiveness(&trim.virtual_inputs());
    assert!(b[(1, 1)] > 0.0 && b[(0, 2)] < 0.0 && b[(2, 0)] > 0.0 && b[(0, 0)] < 0.0);
    // vskye-model.md §4: φ̈/u1 ≈ −40, φ̈/u3 ≈ −7.6 (the doc's rounding:
    // ±0.5 and ±0.05).
    assert!(
        (b[(0, 0)] + 40.0).abs() < 0.5 && (b[(0, 2)] + 7.6).abs() < 0.05,
        "{b}"
    );
    // A pure yaw demand is met without rolling: the roll of u1 is
    // cancelled by u3. One linear step on a smooth map: the residual
    // roll is second order in the step (~1e-3 of the 4 rad/s² asked).
    let a_trim = alloc.rotor_accel(&trim.virtual_inputs()).y;
    let u = alloc.allocate(
        &Vector3::new(0.0, a_trim, 4.0),
        trim.delta,
        &trim.virtual_inputs(),
        0.03,
    );
    assert!(u.u1 > 0.0 && u.u3 < 0.0, "{u:?}");
    assert!(
        alloc.rotor_accel(&u).x.abs() < 4e-3,
        "{}",
        alloc.rotor_accel(&u)
    );
}

#[test]
fn allocation_schedules_tilt_on_throttle_and_keeps_the_motors_pushing() {
    let af = Airframe::default();
    let alloc = Allocator::new(&af);
    let a = Vector3::new(0.0, 3.0, 0.0);
    let solve = |u4: f64| {
        let mut u = Virtual::default();
        for _ in 0..4 {
            u = alloc.allocate(&a, u4, &u, 0.03);
        }
        u
    };
    let (u_lo, u_hi) = (solve(0.075), solve(0.15));
    // Pitch moment = 2 x_m k_T δ sin(u2/2): twice the throttle gives
    // sin(u_lo/2) = 2 sin(u_hi/2) exactly (round-off tolerance).
    assert!(
        ((u_lo.u2 / 2.0).sin() - 2.0 * (u_hi.u2 / 2.0).sin()).abs() < 1e-9,
        "{} {}",
        u_lo.u2,
        u_hi.u2
    );
    assert!(u_lo.u2 > 0.2 && u_hi.u2 > 0.1);
    // A large yaw demand saturates u1 at u4 − floor: both motors stay
    // pushing at ≥ the floor, so no reversal is ever commanded.
    let u = alloc.allocate(
        &Vector3::new(0.0, 0.0, 500.0),
        0.075,
        &Virtual::default(),
        0.03,
    );
    let act = mix(&u);
    assert!(
        (act.delta_r - 0.03).abs() < 1e-12 && act.delta_l > 0.03,
        "{act:?}"
    );
}

#[test]
fn pole_placement_matches_the_double_integrator_formula() {
    // On b/s² the three-point placement is the closed form of vtol.rs.
    let tf = TransferFunction {
        name: "test".into(),
        label: "y".into(),
        num: vec![61.3],
        den: vec![1.0, 0.0, 0.0],
        poles: vec![Complex::new(0.0, 0.0); 2],
        zeros: vec![],
    };
    let PlacedPid { kc, ti, td, poles } = place_pid(&tf, 8.0, 0.7, 3.0).unwrap();
    let (kc2, ti2, td2) =
        vskye_core::autopilot::vtol::pid_for_double_integrator(61.3, 8.0, 0.7, 3.0);
    // Both solve the same 3×3 system exactly: round-off only.
    assert!((kc - kc2).abs() < 1e-9 && (ti - ti2).abs() < 1e-9 && (td - td2).abs() < 1e-9);
    assert_eq!(poles.len(), 3);
    // A negative-gain plant is reported, not silently accepted.
    let neg = TransferFunction {
        num: vec![-61.3],
        ..tf
    };
    assert!(place_pid(&neg, 8.0, 0.7, 3.0).is_err());
}

#[test]
fn design_places_the_requested_poles_and_every_loop_is_stable() {
    let af = Airframe::default();
    let spec = FwDesignSpec::default();
    let (g, r) = FixedWingGains::design(&af, &spec).unwrap();
    vskye_core::problem::Validate::check(&g, "fixed_wing").unwrap();
    // The allocated plants start like 1/s²: unit high-frequency gain,
    // cos α for the sideslip (β̇ = p sin α − r cos α + …); the
    // finite-difference noise is ~1e-9, so 1e-6 is generous.
    let cos_a = g.trim_alpha_rad.cos();
    for (tf, k) in [
        (&r.pitch_plant, 1.0),
        (&r.roll_plant, 1.0),
        (&r.yaw_plant, cos_a),
    ] {
        assert_eq!(tf.order() - (tf.num.len() - 1), 2, "{tf}");
        assert!((tf.gain() - k).abs() < 1e-6, "{tf}");
    }
    for (poles, (w, z, a)) in [
        (&r.pitch_poles, spec.pitch),
        (&r.roll_poles, spec.roll),
        (&r.yaw_poles, spec.yaw),
    ] {
        let want = [
            Complex::new(-z * w, w * (1.0 - z * z).sqrt()),
            Complex::new(-a, 0.0),
        ];
        for p in want {
            // Companion-matrix roots of a degree ≤ 5 polynomial: 1e-6 relative.
            assert!(
                poles.iter().any(|q| (q - p).norm() < 1e-6 * w),
                "{p} not in {poles:?}"
            );
        }
    }
    // Pitch and roll: every closed-loop pole stable. The yaw loop alone
    // keeps the spiral mode (+0.03 /s): the roll and course loops
    // stabilise it, so that single slow pole may stay right of zero.
    assert!(r
        .pitch_poles
        .iter()
        .chain(r.roll_poles.iter())
        .all(|p| p.re < 0.0));
    assert!(r.yaw_poles.iter().filter(|p| p.re >= 0.0).count() <= 1);
    assert!(r.yaw_poles.iter().all(|p| p.re < 0.05));
    // The speed model is the throttle's 2k_T/m (26.19, less the tilt's
    // cos) with drag damping 2D/(mV) = 0.26 /s; ±0.05 and ±0.005 are
    // the printed rounding of these hand checks.
    let (b, a) = r.speed_model;
    assert!(
        (b - 26.05).abs() < 0.05 && (a - 0.26).abs() < 0.005,
        "{b} {a}"
    );
}

#[test]
fn gains_round_trip_through_toml_and_reject_unknown_keys() {
    let g = FixedWingGains::tuned(&Airframe::default()).unwrap();
    let text = toml::to_string(&g).unwrap();
    let back: FixedWingGains = toml::from_str(&text).unwrap();
    assert_eq!(back, g);
    let bad = format!("bogus = 1\n{text}");
    assert!(toml::from_str::<FixedWingGains>(&bad).is_err());
    // A file written before the authority and protection fields existed
    // still loads, with the design's values for them.
    let new_keys = [
        "max_boost_throttle",
        "boost_release_s",
        "max_tracking_error_rad",
        "speed_margin_m_s",
        "speed_band_m_s",
        "ref_omega_rad_s",
        "roll_ref_accel_rad_s2",
    ];
    let old: Vec<&str> = text
        .lines()
        .filter(|l| !new_keys.iter().any(|k| l.starts_with(&format!("{k} ="))))
        .collect();
    assert_eq!(old.len() + new_keys.len(), text.lines().count());
    let back: FixedWingGains = toml::from_str(&old.join("\n")).unwrap();
    assert_eq!(back, g);
}

/// Measured (1 ms RK4, 50 Hz control): altitude within 0.073 m,
/// airspeed within 0.032 m/s, course within 0.06° over 60 s. The same
/// kick with the trim actuators held departs and hits the ground.
#[test]
fn holds_trimmed_level_flight_for_60_s_after_a_kick() {
    let af = Airframe::default();
    let (mut plant, mut ctl, trim) = setup(&af);
    kicked(&mut plant);
    let log = fly(&mut plant, &mut ctl, 60.0, cruise(200.0, 15.0, 0.0));
    assert!(max_dev(&log, 0.0, 200.0, altitude) < 0.5);
    assert!(max_dev(&log, 0.0, 15.0, |s| s.airspeed) < 0.3);
    // Open loop: the phugoid and spiral modes are unstable.
    let mut plant = trimmed_plant(&af, &trim, 200.0);
    kicked(&mut plant);
    let mut worst = 0.0f64;
    for _ in 0..60_000 {
        plant.step(&trim.actuators, DT);
        worst = worst.max((200.0 + plant.state.p_ned.z).abs());
    }
    assert!(worst > 5.0, "open loop stayed within {worst} m");
}

/// Measured: course within 5° (for good) after 4.76 s; altitude within
/// 0.075 m, airspeed within 0.06 m/s; α ≤ 3.16°, |β| ≤ 0.44°, bank peak
/// 30.0° (30° commanded; 36.2° before the roll reference model).
#[test]
fn a_90_degree_bearing_change_completes_in_under_10_s() {
    let af = Airframe::default();
    let (mut plant, mut ctl, _) = setup(&af);
    let log = fly(&mut plant, &mut ctl, 30.0, cruise(200.0, 15.0, BEARING_90));
    let t = settling_time(&log, BEARING_90, 5f64.to_radians(), |s| s.out.course)
        .expect("course settles");
    assert!(t < 10.0, "{t}");
    assert!(max_dev(&log, 0.0, 200.0, altitude) < 5.0);
    assert!(max_dev(&log, 0.0, 15.0, |s| s.airspeed) < 1.5);
    assert!(log.iter().all(|s| s.alpha.abs() < 10f64.to_radians()));
    // No fin: the yaw loop keeps the nose in the wind (sideslip < 3°).
    assert!(log.iter().all(|s| s.beta.abs() < 3f64.to_radians()));
}

/// Measured: within ±1 m (5 %) of 220 m for good after 7.8 s, within
/// ±0.2 m after 13.6 s, overshoot 0.32 m, airspeed within 0.87 m/s,
/// α ≤ 5.5°.
#[test]
fn an_altitude_step_of_20_m_settles() {
    let af = Airframe::default();
    let (mut plant, mut ctl, _) = setup(&af);
    let log = fly(&mut plant, &mut ctl, 40.0, cruise(220.0, 15.0, 0.0));
    let t = settling_time(&log, 220.0, 1.0, altitude).expect("altitude settles");
    assert!(t < 12.0, "{t}");
    assert!(settling_time(&log, 220.0, 0.2, altitude).is_some_and(|t| t < 20.0));
    assert!(log.iter().map(altitude).fold(0.0, f64::max) < 221.0);
    assert!(max_dev(&log, 0.0, 15.0, |s| s.airspeed) < 1.5);
    assert!(log.iter().all(|s| s.alpha.abs() < 10f64.to_radians()));
}

/// Measured: within ±0.25 m/s (5 %) of 20 m/s for good after 4.0 s,
/// ±0.05 after 7.2 s, overshoot 0.32 m/s; altitude within 0.02 m.
#[test]
fn an_airspeed_step_of_5_m_s_settles() {
    let af = Airframe::default();
    let (mut plant, mut ctl, _) = setup(&af);
    let log = fly(&mut plant, &mut ctl, 40.0, cruise(200.0, 20.0, 0.0));
    let t = settling_time(&log, 20.0, 0.25, |s| s.airspeed).expect("airspeed settles");
    assert!(t < 8.0, "{t}");
    assert!(settling_time(&log, 20.0, 0.05, |s| s.airspeed).is_some_and(|t| t < 15.0));
    assert!(max_dev(&log, 0.0, 200.0, altitude) < 0.5);
}

#[test]
fn prioritised_allocation_keeps_pitch_when_roll_does_not_fit() {
    let af = Airframe::default();
    let alloc = Allocator::new(&af);
    let trim = level_trim(&af, 15.0).unwrap();
    let u0 = trim.virtual_inputs();
    let a_trim = alloc.rotor_accel(&u0).y;
    // A demand that fits: the same unclamped Newton step as `allocate`
    // (identical arithmetic up to round-off).
    let fits = Vector3::new(2.0, a_trim + 1.0, -1.0);
    let a = alloc.allocate_prioritised(&fits, u0.u4, &u0, 0.03);
    let b = alloc.allocate(&fits, u0.u4, &u0, 0.03);
    assert!(a.is_met(), "{a:?}");
    assert!(
        (a.u.u1 - b.u1).abs() + (a.u.u2 - b.u2).abs() + (a.u.u3 - b.u3).abs() < 1e-12,
        "{a:?} {b:?}"
    );
    // A 45°-upset-sized roll demand at cruise throttle (the rotors give
    // ≈ 8 rad/s² of roll there). `allocate` clamps u2 out of the full
    // solve and loses the pitch trim; the prioritised one keeps pitch
    // to 1e-9 (Newton steps converge on the smooth map) and gives roll
    // what is left, the same way (sign) as asked.
    let upset = Vector3::new(-50.0, a_trim, 0.0);
    let mut u = u0;
    let mut last = alloc.allocate_prioritised(&upset, u0.u4, &u, 0.03);
    for _ in 0..8 {
        u = last.u;
        last = alloc.allocate_prioritised(&upset, u0.u4, &u, 0.03);
    }
    let got = alloc.rotor_accel(&last.u);
    assert!((got.y - a_trim).abs() < 1e-9, "pitch {got}");
    assert!(got.x < -5.0 && !last.is_met(), "roll {got} {last:?}");
    let act = mix(&last.u);
    let lim = af.tilt_limit_rad + 1e-12;
    assert!(
        act.lambda_r.abs() <= lim && act.lambda_l.abs() <= lim,
        "{act:?}"
    );
    assert!(
        act.delta_r >= 0.03 - 1e-12 && act.delta_l >= 0.03 - 1e-12,
        "{act:?}"
    );
    let mut old = u0;
    for _ in 0..8 {
        old = alloc.allocate(&upset, u0.u4, &old, 0.03);
    }
    assert!(
        (alloc.rotor_accel(&old).y - a_trim).abs() > 1.0,
        "allocate kept pitch: {}",
        alloc.rotor_accel(&old)
    );
    // The same demand fits at a higher throttle: the tilt moments scale
    // with thrust, which is what the controller's authority boost uses.
    let mut u = u0;
    let mut hi = alloc.allocate_prioritised(&upset, 0.6, &u, 0.03);
    for _ in 0..8 {
        u = hi.u;
        hi = alloc.allocate_prioritised(&upset, 0.6, &u, 0.03);
    }
    assert!(hi.is_met(), "{hi:?}");
}

// -----------------------------------------------------------------------
// Larger manoeuvres: the autopilot must never lose the aircraft.

/// What a manoeuvre reached over its whole log.
#[derive(Debug, Clone, Copy)]
struct Envelope {
    roll_max_deg: f64,
    altitude_min_m: f64,
    altitude_max_m: f64,
    alpha_max_deg: f64,
    airspeed_min: f64,
    airspeed_max: f64,
    beta_max_deg: f64,
    throttle_max: f64,
}

fn envelope(log: &[Sample]) -> Envelope {
    let mut e = Envelope {
        roll_max_deg: 0.0,
        altitude_min_m: f64::INFINITY,
        altitude_max_m: f64::NEG_INFINITY,
        alpha_max_deg: 0.0,
        airspeed_min: f64::INFINITY,
        airspeed_max: 0.0,
        beta_max_deg: 0.0,
        throttle_max: f64::NEG_INFINITY,
    };
    for s in log {
        let att = euler_from_quat(&s.state.attitude());
        e.roll_max_deg = e.roll_max_deg.max(att.roll.abs().to_degrees());
        e.altitude_min_m = e.altitude_min_m.min(altitude(s));
        e.altitude_max_m = e.altitude_max_m.max(altitude(s));
        e.alpha_max_deg = e.alpha_max_deg.max(s.alpha.abs().to_degrees());
        e.airspeed_min = e.airspeed_min.min(s.airspeed);
        e.airspeed_max = e.airspeed_max.max(s.airspeed);
        e.beta_max_deg = e.beta_max_deg.max(s.beta.abs().to_degrees());
        e.throttle_max = e.throttle_max.max(s.out.u.u4);
    }
    e
}

/// "Keeps control": |roll| < 60°, never below 150 m, α < 10°, airspeed
/// within [stall + 1, 25] m/s, all through the log.
fn assert_in_control(af: &Airframe, log: &[Sample], what: &str) -> Envelope {
    let e = envelope(log);
    assert!(
        e.roll_max_deg < 60.0
            && e.altitude_min_m > 150.0
            && e.alpha_max_deg < 10.0
            && e.airspeed_min > af.stall_speed_m_s() + 1.0
            && e.airspeed_max < 25.0,
        "{what}: lost control: {e:?}"
    );
    e
}

/// Course error to `bearing`, wrapped, as a function of the sample.
fn course_error(bearing: f64) -> impl Fn(&Sample) -> f64 {
    move |s: &Sample| wrap_pi(s.out.course - bearing)
}

/// Turns of 90°, 135° and 180° (both ways but the ambiguous 180°) with
/// a ±20 m altitude change commanded at the same time, from trimmed
/// level flight at 15 m/s, 200 m. Before the fix every descending case
/// hit the ground: the airspeed loop cut the throttle to the motor
/// floor, u1 (yaw) lost all authority and the tilts saturated.
/// Measured (1 ms RK4, 50 Hz; left and right turns alike): bank peak
/// 30.1°, α ≤ 5.4°, |β| ≤ 1.0°, 14.1–16.7 m/s, throttle ≤ 0.15; course
/// within 5° for good after 4.6/5.1 s (90°, climbing/descending),
/// 6.7/7.4 s (135°), 9.1/9.5 s (180°); altitude within ±1 m after
/// 7.8–9.1 s, overshoot ≤ 0.32 m; airspeed within ±0.5 m/s after
/// 10.3–11.1 s.
#[test]
fn turns_with_altitude_changes_keep_control_and_settle() {
    let af = Airframe::default();
    for turn_deg in [90.0f64, -90.0, 135.0, -135.0, 180.0] {
        for dh in [20.0, -20.0] {
            let what = format!("turn {turn_deg}° with {dh:+} m");
            let bearing = wrap_pi(turn_deg.to_radians());
            let target = 200.0 + dh;
            let (mut plant, mut ctl, _) = setup(&af);
            let log = fly(&mut plant, &mut ctl, 60.0, cruise(target, 15.0, bearing));
            let e = assert_in_control(&af, &log, &what);
            let tc = settling_time(&log, 0.0, 5f64.to_radians(), course_error(bearing));
            let th = settling_time(&log, target, 1.0, altitude);
            let tv = settling_time(&log, 15.0, 0.5, |s| s.airspeed);
            eprintln!("{what}: course {tc:?} s, altitude {th:?} s, airspeed {tv:?} s, {e:?}");
            // The paper's target for 90° (< 10 s); a 180° turn at 30°
            // of bank takes ≈ 8.3 s plus the roll in and out.
            let t_turn = if turn_deg.abs() <= 90.0 { 10.0 } else { 12.0 };
            assert!(tc.is_some_and(|t| t < t_turn), "{what}: course {tc:?}");
            assert!(th.is_some_and(|t| t < 15.0), "{what}: altitude {th:?}");
            assert!(tv.is_some_and(|t| t < 15.0), "{what}: airspeed {tv:?}");
            // No overshoot beyond 1 m of the new altitude.
            assert!(
                e.altitude_max_m < target.max(200.0) + 1.0
                    && e.altitude_min_m > target.min(200.0) - 1.0,
                "{what}: {e:?}"
            );
            // Settled at the end: within 1°, 0.1 m, 0.1 m/s.
            let last = &log[log.len() - 50..];
            assert!(max_dev(last, 0.0, 0.0, course_error(bearing)) < 1f64.to_radians());
            assert!(max_dev(last, 0.0, target, altitude) < 0.1, "{what}");
            assert!(max_dev(last, 0.0, 15.0, |s| s.airspeed) < 0.1, "{what}");
        }
    }
}

/// The case of the report: trimmed at 16 m/s, the next waypoint asks
/// for 15 m/s, a 120° turn and 20 m down at once. The airspeed step
/// alone cut the throttle to the floor (0.082 → 0.03 in one sample);
/// it then spiralled into the ground. Measured: bank peak 30.0°,
/// 14.9–16.7 m/s, α ≤ 2.9°.
#[test]
fn slowing_down_while_turning_and_descending_keeps_control() {
    let af = Airframe::default();
    let trim = level_trim(&af, 16.0).unwrap();
    let mut plant = trimmed_plant(&af, &trim, 220.0);
    let gains = FixedWingGains::tuned(&af).unwrap();
    let mut ctl = FixedWingController::new(&af, &gains, 0.02);
    ctl.preload(&trim.virtual_inputs(), &Estimate::of_plant(&plant));
    let bearing = 120f64.to_radians();
    let log = fly(&mut plant, &mut ctl, 60.0, cruise(200.0, 15.0, bearing));
    let e = assert_in_control(&af, &log, "16 → 15 m/s, 120°, −20 m");
    eprintln!("16 → 15 m/s, 120°, −20 m: {e:?}");
    assert!(e.roll_max_deg < 35.0 && e.airspeed_max < 18.0, "{e:?}");
    let last = &log[log.len() - 50..];
    assert!(max_dev(last, 0.0, 0.0, course_error(bearing)) < 1f64.to_radians());
    assert!(max_dev(last, 0.0, 200.0, altitude) < 0.2);
    assert!(max_dev(last, 0.0, 15.0, |s| s.airspeed) < 0.2);
}

/// 15 → 12 m/s, then 12 → 20 m/s after 30 s. Measured: within
/// ±0.25 m/s of 12 after 5.2 s, of 20 after 5.3 s (overshoot 0.61 m/s);
/// altitude within 0.04 m, α ≤ 4.4°.
#[test]
fn airspeed_steps_from_12_to_20_m_s_keep_control_and_settle() {
    let af = Airframe::default();
    let (mut plant, mut ctl, _) = setup(&af);
    let log = fly(&mut plant, &mut ctl, 60.0, |t| FwRefs {
        altitude_m: 200.0,
        airspeed_m_s: if t < 30.0 { 12.0 } else { 20.0 },
        bearing_rad: 0.0,
    });
    let e = assert_in_control(&af, &log, "12 → 20 m/s");
    let (slow, fast) = log.split_at(log.iter().position(|s| s.t >= 30.0).unwrap());
    let t12 = settling_time(slow, 12.0, 0.25, |s| s.airspeed);
    let t20 = settling_time(fast, 20.0, 0.25, |s| s.airspeed).map(|t| t - 30.0);
    eprintln!("airspeed steps: 12 after {t12:?} s, 20 after {t20:?} s, {e:?}");
    assert!(t12.is_some_and(|t| t < 8.0), "{t12:?}");
    assert!(t20.is_some_and(|t| t < 8.0), "{t20:?}");
    assert!(e.airspeed_max < 21.0 && e.airspeed_min > 11.5, "{e:?}");
    assert!(max_dev(&log, 0.0, 200.0, altitude) < 1.0, "{e:?}");
    assert!(max_dev(&log[log.len() - 50..], 0.0, 20.0, |s| s.airspeed) < 0.05);
}

/// A 3 m/s crosswind (from the west) starts at once while flying north
/// (β jumps to 11.3°), then a 90° turn into a tailwind and a 180° one
/// into a headwind. The yaw loop turns the nose into the wind and the
/// course loop crabs. Measured: the course never leaves ±2° on the gust;
/// within 2° of the new leg after 6.1 s (90°) and 9.1 s (180°); β 0.00°
/// at the end of each leg; bank ≤ 30.0°, altitude within 0.07 m,
/// 14.9–15.5 m/s, α ≤ 3.2°.
#[test]
fn a_3_m_s_crosswind_keeps_control_through_turns() {
    let af = Airframe::default();
    let (mut plant, mut ctl, _) = setup(&af);
    plant.wind_ned = Vector3::new(0.0, 3.0, 0.0);
    let leg = |t: f64| {
        if t < 30.0 {
            0.0
        } else if t < 60.0 {
            BEARING_90
        } else {
            -BEARING_90
        }
    };
    let log = fly(&mut plant, &mut ctl, 90.0, move |t| FwRefs {
        altitude_m: 200.0,
        airspeed_m_s: 15.0,
        bearing_rad: leg(t),
    });
    let e = assert_in_control(&af, &log, "crosswind");
    for (from, to) in [(0.0, 30.0), (30.0, 60.0), (60.0, 90.0)] {
        let part: Vec<Sample> = log
            .iter()
            .filter(|s| s.t >= from && s.t < to)
            .copied()
            .collect();
        let b = leg(from);
        let tc = settling_time(&part, 0.0, 2f64.to_radians(), course_error(b)).map(|t| t - from);
        // Crabbing: the nose into the air-relative velocity.
        let beta = max_dev(&part, to - 10.0, 0.0, |s| s.beta);
        eprintln!(
            "crosswind leg {:.0}°: course within 2° after {tc:?} s, |β| {:.2}° at the end",
            b.to_degrees(),
            beta.to_degrees()
        );
        let limit = if from == 0.0 { 1.0 } else { 15.0 };
        assert!(tc.is_some_and(|t| t < limit), "leg {b}: {tc:?}");
        assert!(beta < 0.5f64.to_radians(), "leg {b}: β {beta}");
    }
    eprintln!("crosswind: {e:?}");
    assert!(max_dev(&log, 0.0, 200.0, altitude) < 1.0, "{e:?}");
    assert!(max_dev(&log, 0.0, 15.0, |s| s.airspeed) < 1.0, "{e:?}");
}

/// The aircraft is rolled 45° (either way) in trimmed flight. The
/// references restart from the aircraft and slew back; the throttle is
/// boosted briefly for roll authority. Measured: |φ| < 5° after 0.56 s,
/// overshoot 7.2°, altitude within 0.06 m, |β| ≤ 1.5°, throttle peak
/// 0.14, back on course (±1°) after 2.7 s. Before the fix the tilts
/// flipped between their limits and it hit the ground after 11–27 s.
#[test]
fn a_45_degree_bank_upset_is_recovered() {
    let af = Airframe::default();
    for bank in [45f64, -45.0] {
        let what = format!("{bank}° upset");
        let (mut plant, mut ctl, _) = setup(&af);
        let mut att = euler_from_quat(&plant.state.attitude());
        att.roll = bank.to_radians();
        plant.state.q = quat_from_euler(att).into_inner();
        let log = fly(&mut plant, &mut ctl, 30.0, cruise(200.0, 15.0, 0.0));
        let e = assert_in_control(&af, &log, &what);
        let roll = |s: &Sample| euler_from_quat(&s.state.attitude()).roll;
        let t5 = log
            .iter()
            .find(|s| roll(s).abs() < 5f64.to_radians())
            .map(|s| s.t);
        let overshoot = log
            .iter()
            .map(|s| -roll(s).to_degrees() * bank.signum())
            .fold(0.0, f64::max);
        let tc = settling_time(&log, 0.0, 1f64.to_radians(), course_error(0.0));
        eprintln!("{what}: |φ| < 5° at {t5:?} s, overshoot {overshoot:.1}°, course ±1° after {tc:?} s, {e:?}");
        assert!(t5.is_some_and(|t| t < 1.5), "{what}: {t5:?}");
        assert!(overshoot < 15.0, "{what}: {overshoot}");
        assert!(tc.is_some_and(|t| t < 10.0), "{what}: {tc:?}");
        assert!(max_dev(&log, 0.0, 200.0, altitude) < 2.0, "{what}: {e:?}");
        assert!(max_dev(&log[log.len() - 50..], 0.0, 0.0, roll) < 0.5f64.to_radians());
    }
}

/// The mission of the report (level start east at 200 m, 15 m/s,
/// waypoints (0, 600, −200) → (500, 300, −220) at 16 m/s → (0, 0,
/// −200)), flown through `sim`: it used to spiral into the ground at
/// 88 s. Measured: completed at 116.1 s, bank ≤ 30.1°, never below
/// 199.8 m, ≤ 16.7 m/s, α ≤ 5.1°.
#[test]
fn the_reported_waypoint_mission_completes() {
    use vskye_core::sim::Outcome;
    let src = r#"
name = "lc"
duration = 300.0
[initial]
kind = "level"
position_ned = [0.0, 0.0, -200.0]
heading_deg = 90.0
airspeed_m_s = 15.0
[[phases]]
kind = "fixed_wing"
airspeed_m_s = 15.0
waypoints = [
  { position_ned = [0.0, 600.0, -200.0] },
  { position_ned = [500.0, 300.0, -220.0], airspeed_m_s = 16.0 },
  { position_ned = [0.0, 0.0, -200.0], acceptance_radius_m = 40.0 },
]
"#;
    let common::flight::Flight { samples, report } = common::flight::fly_text(src);
    assert_eq!(report.outcome, Outcome::Completed, "{}", report.summary());
    let roll = samples
        .iter()
        .map(|s| s.euler.roll.abs())
        .fold(0.0, f64::max);
    let h_min = samples
        .iter()
        .map(|s| -s.state.p_ned.z)
        .fold(f64::INFINITY, f64::min);
    let v_max = samples.iter().map(|s| s.airspeed).fold(0.0, f64::max);
    let alpha = samples.iter().map(|s| s.alpha.abs()).fold(0.0, f64::max);
    eprintln!(
        "reported mission: {:?} at {:.1} s, bank {:.1}°, lowest {h_min:.1} m, {v_max:.1} m/s, α {:.2}°",
        report.outcome,
        report.sim_time_s,
        roll.to_degrees(),
        alpha.to_degrees()
    );
    assert!(
        roll < 35f64.to_radians() && h_min > 195.0 && v_max < 18.0,
        "{roll} {h_min} {v_max}"
    );
    assert!(alpha < 6f64.to_radians());
}
