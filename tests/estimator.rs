//! The estimator on synthetic trajectories written analytically (true
//! state, specific force and air velocity consistent by construction),
//! sampled by the sensor suite at 1 ms substeps and updated at 50 Hz:
//! convergence from a wrong initial attitude, and error bounds in a
//! nose-down hover, a yawing hover, a coordinated level turn at 15 m/s
//! and a pitch sweep from nose down to level (through the 3-2-1 Euler
//! singularity). Run with `--nocapture` to see the measured figures.

use nalgebra::{UnitQuaternion, Vector3};
use vskye_core::estimator::{AttitudeFilterKind, Estimator, EstimatorParams, HorizontalNav, Init};
use vskye_core::frames::q_nose_down;
use vskye_core::sensors::{Readings, SensorSuite, SensorsConfig, Truth, GRAVITY_M_S2};

const PHYSICS_DT: f64 = 1e-3;
const SUBSTEPS: u64 = 20;
const TS: f64 = 0.02;
const ALT: f64 = 50.0;

fn g_ned() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, GRAVITY_M_S2)
}

/// Truth from attitude, body rate, NED position/velocity/acceleration (no wind).
fn truth(
    t: f64,
    q: UnitQuaternion<f64>,
    w_ned: Vector3<f64>,
    p: Vector3<f64>,
    v: Vector3<f64>,
    a: Vector3<f64>,
) -> Truth {
    let v_body = q.inverse_transform_vector(&v);
    Truth {
        t_s: t,
        p_ned: p,
        v_body,
        q,
        w_body: q.inverse_transform_vector(&w_ned),
        f_body: q.inverse_transform_vector(&(a - g_ned())),
        v_air_body: v_body,
    }
}

fn qz(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a)
}

fn hover(t: f64) -> Truth {
    let z = Vector3::zeros();
    truth(t, q_nose_down(), z, Vector3::new(0.0, 0.0, -ALT), z, z)
}

const YAW_RATE: f64 = 0.5;
fn yawing_hover(t: f64) -> Truth {
    let z = Vector3::zeros();
    let w = Vector3::new(0.0, 0.0, YAW_RATE);
    truth(
        t,
        qz(YAW_RATE * t) * q_nose_down(),
        w,
        Vector3::new(0.0, 0.0, -ALT),
        z,
        z,
    )
}

const V_TURN: f64 = 15.0;
const BANK: f64 = 30.0;
/// Coordinated level turn: bank 30°, Ω = g tan φ / V (0.378 rad/s,
/// a_c = 5.66 m/s², 16.6 s per turn).
fn turn(t: f64) -> Truth {
    let phi = BANK.to_radians();
    let om = GRAVITY_M_S2 * phi.tan() / V_TURN;
    let psi = om * t;
    let q = qz(psi) * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), phi);
    let r = V_TURN / om;
    let p = Vector3::new(r * psi.sin(), r * (1.0 - psi.cos()), -ALT);
    let v = Vector3::new(V_TURN * psi.cos(), V_TURN * psi.sin(), 0.0);
    let a = Vector3::new(-psi.sin(), psi.cos(), 0.0) * (V_TURN * om);
    truth(t, q, Vector3::new(0.0, 0.0, om), p, v, a)
}

const SWEEP_START: f64 = 2.0;
const SWEEP_S: f64 = 4.0;
/// Hover nose down for 2 s, then pitch from −90° to 0 in 4 s along a
/// cosine ramp while accelerating north to 15 m/s, then level.
fn pitch_sweep(t: f64) -> Truth {
    use std::f64::consts::{FRAC_PI_2, PI};
    let tau = ((t - SWEEP_START) / SWEEP_S).clamp(0.0, 1.0);
    let inside = t > SWEEP_START && t < SWEEP_START + SWEEP_S;
    let s = (1.0 - (PI * tau).cos()) / 2.0;
    let ds = if inside {
        PI / (2.0 * SWEEP_S) * (PI * tau).sin()
    } else {
        0.0
    };
    // Distance north: ∫ 15 s dt.
    let dist = |t: f64| {
        let tau = ((t - SWEEP_START) / SWEEP_S).clamp(0.0, 1.0);
        let ramp = SWEEP_S * (tau / 2.0 - (PI * tau).sin() / (2.0 * PI));
        15.0 * (ramp + (t - SWEEP_START - SWEEP_S).max(0.0))
    };
    let theta = -FRAC_PI_2 + FRAC_PI_2 * s;
    let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), theta);
    let w_body = Vector3::new(0.0, FRAC_PI_2 * ds, 0.0);
    let v = Vector3::new(15.0 * s, 0.0, 0.0);
    let a = Vector3::new(15.0 * ds, 0.0, 0.0);
    truth(t, q, q * w_body, Vector3::new(dist(t), 0.0, -ALT), v, a)
}

/// Sensor defaults except the GNSS's slow position wander (2.1 m σ,
/// τ 60 s), which no filter can remove and which would swamp the
/// position bounds: 0.5 m white noise instead.
fn test_sensors() -> SensorsConfig {
    let mut c = SensorsConfig {
        enabled: true,
        ..SensorsConfig::default()
    };
    c.gnss.pos_markov_h_m = 0.0;
    c.gnss.pos_markov_v_m = 0.0;
    c.gnss.pos_noise_m = 0.5;
    c
}

#[derive(Debug, Default)]
struct Errors {
    att_rms_deg: f64,
    att_max_deg: f64,
    pos_rms_m: f64,
    pos_max_m: f64,
    alt_max_m: f64,
    vel_rms_m_s: f64,
    airspeed_rms_m_s: f64,
    airspeed_max_m_s: f64,
    airspeed_valid_steps: usize,
    /// First time after which the attitude error stayed below 2°.
    settled_2deg_s: f64,
    /// Whether the estimate ever equalled the truth bit for bit.
    ever_exact: bool,
}

struct Run {
    sensors: SensorsConfig,
    est: EstimatorParams,
    seed: u64,
    duration_s: f64,
    /// Error in the initial attitude (rotation vector, rad, body axes).
    init_error: Option<Vector3<f64>>,
    /// Errors are counted from this time on.
    score_from_s: f64,
}

fn run(traj: fn(f64) -> Truth, r: &Run) -> Errors {
    let mut suite = SensorSuite::new(&r.sensors, r.seed);
    let t0 = traj(0.0);
    let attitude = r
        .init_error
        .map(|e| t0.q * UnitQuaternion::from_scaled_axis(e));
    let init = Init {
        attitude: attitude.or(Some(t0.q)),
        p_ned: t0.p_ned,
        v_ned: t0.v_ned(),
    };
    let mut est = Estimator::new(&r.est, &init);
    let mut readings = Readings::default();
    let mut e = Errors::default();
    let (mut n, mut na) = (0usize, 0usize);
    let (mut att2, mut pos2, mut vel2, mut as2) = (0.0, 0.0, 0.0, 0.0);
    let steps = (r.duration_s / PHYSICS_DT).round() as u64;
    for j in 0..=steps {
        let t = j as f64 * PHYSICS_DT;
        let tr = traj(t);
        suite.sample(&tr, &mut readings);
        if j == 0 || j % SUBSTEPS != 0 {
            continue;
        }
        let x = *est.update(t, TS, &mut readings);
        let att = x.q.angle_to(&tr.q).to_degrees();
        if att >= 2.0 {
            e.settled_2deg_s = t;
        }
        if t < r.score_from_s {
            continue;
        }
        e.ever_exact |= x.q == tr.q;
        n += 1;
        att2 += att * att;
        e.att_max_deg = e.att_max_deg.max(att);
        let dp = (x.p_ned - tr.p_ned).norm();
        pos2 += dp * dp;
        e.pos_max_m = e.pos_max_m.max(dp);
        e.alt_max_m = e.alt_max_m.max((x.altitude_m() + tr.p_ned.z).abs());
        vel2 += (x.v_ned - tr.v_ned()).norm_squared();
        if x.airspeed_valid {
            let da = x.airspeed_m_s - tr.v_air_body.norm();
            na += 1;
            as2 += da * da;
            e.airspeed_max_m_s = e.airspeed_max_m_s.max(da.abs());
        }
    }
    e.att_rms_deg = (att2 / n as f64).sqrt();
    e.pos_rms_m = (pos2 / n as f64).sqrt();
    e.vel_rms_m_s = (vel2 / n as f64).sqrt();
    e.airspeed_valid_steps = na;
    e.airspeed_rms_m_s = if na > 0 {
        (as2 / na as f64).sqrt()
    } else {
        0.0
    };
    e
}

fn params(kind: AttitudeFilterKind) -> EstimatorParams {
    EstimatorParams {
        attitude: kind,
        ..EstimatorParams::default()
    }
}

fn base(kind: AttitudeFilterKind, duration_s: f64) -> Run {
    Run {
        sensors: test_sensors(),
        est: params(kind),
        seed: 11,
        duration_s,
        init_error: None,
        score_from_s: 0.0,
    }
}

const BOTH: [AttitudeFilterKind; 2] = [AttitudeFilterKind::Paper, AttitudeFilterKind::Aided];

/// Constant 15 m/s north, level (pitch 0): the GNSS latency test.
fn straight_level(t: f64) -> Truth {
    let z = Vector3::zeros();
    let v = Vector3::new(15.0, 0.0, 0.0);
    let p = Vector3::new(15.0 * t, 0.0, -ALT);
    truth(t, UnitQuaternion::identity(), z, p, v, z)
}

fn show(what: &str, e: &Errors) {
    eprintln!(
        "{what}: attitude rms {:.2}° max {:.2}° (settled < 2° at {:.2} s); position rms {:.2} m max {:.2} m; \
         altitude max {:.2} m; velocity rms {:.3} m/s; airspeed rms {:.3} max {:.3} m/s over {} valid steps",
        e.att_rms_deg,
        e.att_max_deg,
        e.settled_2deg_s,
        e.pos_rms_m,
        e.pos_max_m,
        e.alt_max_m,
        e.vel_rms_m_s,
        e.airspeed_rms_m_s,
        e.airspeed_max_m_s,
        e.airspeed_valid_steps
    );
}

/// The noise really reaches the estimate (it is never the truth) but stays
/// close to it.
fn assert_not_exact(e: &Errors) {
    assert!(!e.ever_exact);
    assert!(e.att_rms_deg > 0.01, "{e:?}");
}

#[test]
fn converges_from_a_45_degree_wrong_attitude_in_hover() {
    // 45° about (1, 1, 1)/√3: tilt and heading wrong together.
    for kind in BOTH {
        for seed in [1, 2, 3] {
            let mut r = base(kind, 15.0);
            r.seed = seed;
            r.init_error = Some(Vector3::new(1.0, 1.0, 1.0).normalize() * 45f64.to_radians());
            r.score_from_s = 8.0;
            let e = run(hover, &r);
            show(&format!("{kind:?} converge seed {seed}"), &e);
            // The paper's filter has no bias estimate: it settles at
            // |gyro bias| / k_acc (2.5° for seed 3's 2.5 σ bias); the
            // aided filter learns the bias slowly (k_i 0.1 /s², learning
            // gated below 3° of error): within 8 s both are under 2.5-3°.
            let bound = match kind {
                AttitudeFilterKind::Paper => 3.0,
                AttitudeFilterKind::Aided => 2.5,
            };
            assert!(e.att_max_deg < bound, "{kind:?}: {e:?}");
        }
    }
}

#[test]
fn converges_from_60_degrees_nose_up_of_the_truth() {
    // A large pure tilt error (the start of a transition got wrong).
    for kind in BOTH {
        let mut r = base(kind, 15.0);
        r.init_error = Some(Vector3::new(0.0, 60f64.to_radians(), 0.0));
        r.score_from_s = 10.0;
        let e = run(hover, &r);
        show(&format!("{kind:?} converge 60°"), &e);
        assert!(
            e.settled_2deg_s < 10.0 && e.att_max_deg < 2.0,
            "{kind:?}: {e:?}"
        );
    }
}

#[test]
fn initialises_from_accelerometer_and_magnetometer() {
    for kind in BOTH {
        let r = base(kind, 1.0);
        let mut suite = SensorSuite::new(&r.sensors, 5);
        let tr = hover(0.0);
        let init = Init {
            attitude: None,
            p_ned: tr.p_ned,
            v_ned: Vector3::zeros(),
        };
        let mut est = Estimator::new(&r.est, &init);
        let mut readings = Readings::default();
        assert!(!est.estimate().valid);
        for j in 0..=20 {
            suite.sample(&hover(j as f64 * PHYSICS_DT), &mut readings);
        }
        let x = *est.update(0.02, TS, &mut readings);
        assert!(x.valid);
        // Turn-on accelerometer bias σ 0.05 m/s² is 0.3° of tilt; the
        // magnetometer noise 0.3 µT on 25 µT horizontal is 0.7°.
        let err = x.q.angle_to(&tr.q).to_degrees();
        eprintln!("{kind:?} TRIAD error {err:.3}°");
        assert!(err < 1.5, "{err}");
    }
}

#[test]
fn hover_nose_down_error_bounds() {
    for kind in BOTH {
        let e = run(hover, &base(kind, 20.0));
        show(&format!("{kind:?} hover"), &e);
        assert_not_exact(&e);
        // Attitude: the paper's filter keeps bias / k_acc of tilt
        // (0.5 °/s gyro bias σ → ≈ 0.5° per axis); the aided one learns it.
        assert!(
            e.att_rms_deg < 1.2 && e.att_max_deg < 2.0,
            "{kind:?}: {e:?}"
        );
        // Position: GNSS 0.5 m white, τ 2.5 s.
        assert!(e.pos_rms_m < 0.5 && e.pos_max_m < 1.2, "{kind:?}: {e:?}");
        // Altitude: baro 1.2 Pa noise + 6 Pa drift (its start value is
        // referenced out; 20 s of a 300 s Gauss-Markov moves ≈ 0.15 m).
        assert!(e.alt_max_m < 0.4, "{kind:?}: {e:?}");
        // Hover in still air: the pitot reads nothing, the flag says so.
        assert_eq!(e.airspeed_valid_steps, 0);
    }
}

#[test]
fn constant_rate_yaw_in_hover_error_bounds() {
    for kind in BOTH {
        let e = run(yawing_hover, &base(kind, 20.0));
        show(&format!("{kind:?} yaw 0.5 rad/s"), &e);
        assert_not_exact(&e);
        assert!(
            e.att_rms_deg < 1.5 && e.att_max_deg < 2.5,
            "{kind:?}: {e:?}"
        );
        assert!(e.pos_rms_m < 0.5 && e.pos_max_m < 1.2, "{kind:?}: {e:?}");
    }
}

#[test]
fn coordinated_turn_paper_filter_leans_the_aided_one_does_not() {
    // 30° bank at 15 m/s (a_c = 5.66 m/s²), 20 s = 1.2 turns, from a
    // correct start.
    let paper = run(turn, &base(AttitudeFilterKind::Paper, 20.0));
    let aided = run(turn, &base(AttitudeFilterKind::Aided, 20.0));
    show("Paper turn", &paper);
    show("Aided turn", &aided);
    assert_not_exact(&aided);
    // The paper's filter takes the apparent vertical for the vertical:
    // its error grows to the bank angle and beyond.
    assert!(paper.att_max_deg > 20.0, "{paper:?}");
    assert!(
        aided.att_rms_deg < 1.5 && aided.att_max_deg < 2.5,
        "{aided:?}"
    );
    assert!(aided.pos_rms_m < 0.5 && aided.pos_max_m < 1.2, "{aided:?}");
    assert!(aided.alt_max_m < 0.4, "{aided:?}");
    // The pitot sees the whole 15 m/s (zero α and β here) at 1 Pa noise:
    // 0.054 m/s σ.
    assert_eq!(aided.airspeed_valid_steps, 1000);
    assert!(
        aided.airspeed_rms_m_s < 0.1 && aided.airspeed_max_m_s < 0.3,
        "{aided:?}"
    );
}

#[test]
fn pitch_sweep_through_the_euler_singularity() {
    // −90° to 0 in 4 s while accelerating to 15 m/s (peak 5.9 m/s²).
    let paper = run(pitch_sweep, &base(AttitudeFilterKind::Paper, 10.0));
    let aided = run(pitch_sweep, &base(AttitudeFilterKind::Aided, 10.0));
    show("Paper sweep", &paper);
    show("Aided sweep", &aided);
    assert_not_exact(&aided);
    assert!(
        aided.att_rms_deg < 1.2 && aided.att_max_deg < 2.0,
        "{aided:?}"
    );
    assert!(aided.pos_rms_m < 0.5 && aided.pos_max_m < 1.2, "{aided:?}");
    // The paper's filter is pulled by the dive's acceleration but stays
    // bounded (quaternion: nothing blows up at −90°).
    assert!(paper.att_max_deg < 30.0, "{paper:?}");
    // Airspeed where flagged valid: the pitot reads V cos(flow angle),
    // ≤ 20° → ≤ 0.9 m/s low at 15 m/s, plus noise.
    assert!(aided.airspeed_valid_steps > 200);
    assert!(
        aided.airspeed_max_m_s < 1.0 && aided.airspeed_rms_m_s < 0.3,
        "{aided:?}"
    );
}

#[test]
fn raw_imu_samples_give_the_same_accuracy() {
    // Every 250 Hz sample integrated (imu_average 1) instead of the
    // default per-period mean: same bounds in the turn and the sweep.
    for (name, traj, dur) in [
        ("turn", turn as fn(f64) -> Truth, 20.0),
        ("sweep", pitch_sweep, 10.0),
    ] {
        let mut r = base(AttitudeFilterKind::Aided, dur);
        r.sensors.imu_average = 1;
        let e = run(traj, &r);
        show(&format!("Aided {name}, raw IMU"), &e);
        assert!(e.att_rms_deg < 1.5 && e.att_max_deg < 2.5, "{e:?}");
        assert!(e.pos_rms_m < 0.5 && e.pos_max_m < 1.2, "{e:?}");
    }
}

#[test]
fn gnss_latency_is_compensated() {
    // 15 m/s straight and level; the receiver delivers 0.12 s late.
    // On the filter that follows the receiver's position, where a late fix
    // costs most (the default integrates the velocity: 0.12 m either way).
    let complementary = || {
        let mut r = base(AttitudeFilterKind::Aided, 15.0);
        r.est.nav.horizontal = HorizontalNav::Complementary;
        r.score_from_s = 5.0;
        r
    };
    let with = run(straight_level, &complementary());
    let mut r = complementary();
    r.est.nav.gnss_delay_s = 0.0;
    let without = run(straight_level, &r);
    show("latency compensated", &with);
    show("latency ignored", &without);
    // Ignored, the estimate sits V·latency = 1.8 m behind.
    assert!(without.pos_rms_m > 1.4, "{without:?}");
    assert!(with.pos_rms_m < 0.5, "{with:?}");
}
