//! Issue 20: the downward rangefinder (`[sensors.rangefinder]`), the
//! estimator's height above the ground from it, the landing on it, and
//! the RTK receiver class (`[sensors.gnss] kind = "rtk"`). Statistical
//! tolerances are 4 predicted standard deviations of the estimator used.

mod common;

use common::flight::fly_text;
use nalgebra::{UnitQuaternion, Vector3};
use vskye_core::frames::{q_nose_down, vertical_from_quat};
use vskye_core::sensors::rangefinder::beam_distance_m;
use vskye_core::sensors::{
    Gnss, GnssKind, GnssParams, RangeSample, Rangefinder, RangefinderParams, Readings, SensorSuite,
    SensorsConfig, Truth, GRAVITY_M_S2,
};
use vskye_core::sim::Outcome;
use vskye_core::telemetry::{Mode, Sample};

/// At rest at `height_m` above the ground with attitude `q`, at `t_s`.
fn at(t_s: f64, height_m: f64, q: UnitQuaternion<f64>) -> Truth {
    Truth {
        t_s,
        p_ned: Vector3::new(3.0, -2.0, -height_m),
        v_body: Vector3::zeros(),
        q,
        w_body: Vector3::zeros(),
        f_body: q.inverse_transform_vector(&Vector3::new(0.0, 0.0, -GRAVITY_M_S2)),
        v_air_body: Vector3::zeros(),
    }
}

/// Nose down (the beam straight down), then tilted `tilt_deg` about the
/// body's Y_B axis (the vertical Euler θ_v at zero heading).
fn tilted(tilt_deg: f64) -> UnitQuaternion<f64> {
    q_nose_down() * UnitQuaternion::from_euler_angles(0.0, tilt_deg.to_radians(), 0.0)
}

/// The noiseless reading at `height_m` and `tilt_deg`.
fn read(p: &RangefinderParams, height_m: f64, tilt_deg: f64) -> Option<f64> {
    let mut r = Rangefinder::new(p, 1);
    r.sample(&at(0.0, height_m, tilted(tilt_deg)))
        .expect("due at t = 0")
        .range_m
}

fn noiseless() -> RangefinderParams {
    RangefinderParams {
        noise_m: 0.0,
        ..Default::default()
    }
}

#[test]
fn the_beam_is_the_thrust_axis_and_tilt_lengthens_it() {
    // Nose down the beam (+X_B) points straight down: the reading is the
    // height plus the mount's clearance.
    let p = noiseless();
    assert_eq!(read(&p, 5.0, 0.0), Some(5.0 + p.ground_clearance_m));
    for tilt in [10.0f64, 30.0, 44.0] {
        let want = 5.0 / tilt.to_radians().cos() + p.ground_clearance_m;
        let got = read(&p, 5.0, tilt).expect("a return within 45°");
        assert!((got - want).abs() < 1e-12, "{tilt}°: {got} against {want}");
    }
    // Any axis of tilt: the same θ about the other body axis.
    let q = q_nose_down() * UnitQuaternion::from_euler_angles(0.0, 0.0, 30f64.to_radians());
    let d = beam_distance_m(&q, 5.0).unwrap();
    assert!((d - 5.0 / 30f64.to_radians().cos()).abs() < 1e-12, "{d}");
    // Level (wing-borne) the beam is along the horizon; climbing nose up it
    // points into the sky.
    let level = UnitQuaternion::identity();
    assert_eq!(beam_distance_m(&level, 5.0), None);
    assert_eq!(beam_distance_m(&tilted(100.0), 5.0), None);
}

#[test]
fn no_reading_out_of_range_oblique_or_above_the_horizon() {
    let p = noiseless();
    // Beyond 12 m, and beyond 45° of incidence.
    assert_eq!(read(&p, 11.7, 0.0), Some(11.95));
    assert_eq!(read(&p, 11.8, 0.0), None);
    assert_eq!(read(&p, 5.0, 46.0), None);
    // Even a sensor that takes any incidence sees nothing above the
    // horizon.
    let wide = RangefinderParams {
        max_incidence_deg: 89.9,
        ..noiseless()
    };
    assert!(read(&wide, 0.5, 85.0).is_some());
    assert_eq!(read(&wide, 0.5, 95.0), None);
    assert_eq!(read(&wide, 0.5, 180.0), None);
    // Closer than its 0.1 m minimum: none (no clearance).
    let bare = RangefinderParams {
        ground_clearance_m: 0.0,
        ..noiseless()
    };
    assert_eq!(read(&bare, 0.05, 0.0), None);
    assert_eq!(read(&bare, 0.15, 0.0), Some(0.15));
    // Standing on the pad the default mount reads its clearance.
    assert_eq!(read(&p, 0.0, 0.0), Some(0.25));
}

#[test]
fn noise_mean_and_spread_match_the_parameters() {
    let p = RangefinderParams::default();
    let mut r = Rangefinder::new(&p, 11);
    let n = 4000;
    let x: Vec<f64> = (0..n)
        .map(|k| {
            r.sample(&at(k as f64 * 0.01, 3.0, q_nose_down()))
                .and_then(|s| s.range_m)
                .expect("a reading every 10 ms")
        })
        .collect();
    let mean = x.iter().sum::<f64>() / n as f64;
    let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    // Mean: σ/√n = 0.3 mm; sd: σ/√(2n) ≈ 1.1 %.
    let nf = n as f64;
    assert!((mean - 3.25).abs() < 4.0 * p.noise_m / nf.sqrt(), "{mean}");
    assert!(
        (sd / p.noise_m - 1.0).abs() < 4.0 / (2.0 * nf).sqrt(),
        "{sd}"
    );
}

#[test]
fn it_samples_at_its_rate_in_the_suite_and_reads_nothing_when_off() {
    let count = |c: &SensorsConfig| {
        let mut suite = SensorSuite::new(c, 1);
        let mut r = Readings::default();
        let mut n = 0;
        for k in 0..10_000 {
            suite.sample(&at(k as f64 * 1e-3, 4.0, q_nose_down()), &mut r);
            n += r.range.is_some() as usize;
            r.clear();
        }
        n
    };
    let c = SensorsConfig::default();
    assert_eq!(count(&c), 1000, "100 Hz over 10 s");
    let mut slow = c.clone();
    slow.rangefinder.rate_hz = 20.0;
    assert_eq!(count(&slow), 200);
    let mut off = c.clone();
    off.rangefinder.enabled = false;
    assert_eq!(count(&off), 0);
}

/// The suite's readings every 20 ms for 4 s.
fn record(c: &SensorsConfig, seed: u64) -> Vec<Readings> {
    let mut suite = SensorSuite::new(c, seed);
    let mut r = Readings::default();
    let mut out = Vec::new();
    for k in 0..4000 {
        let t = k as f64 * 1e-3;
        suite.sample(&at(t, 2.0 + t, tilted(10.0 * t)), &mut r);
        if k % 20 == 19 {
            out.push(std::mem::take(&mut r));
        }
    }
    out
}

#[test]
fn seeded_deterministic_and_on_its_own_stream() {
    let c = SensorsConfig::default();
    let a = record(&c, 5);
    assert_eq!(a, record(&c, 5));
    let ranges =
        |r: &[Readings]| -> Vec<Option<RangeSample>> { r.iter().map(|x| x.range).collect() };
    assert_ne!(ranges(&a), ranges(&record(&c, 6)));
    // Without the rangefinder every other sensor reads bit for bit the same.
    let mut off = c.clone();
    off.rangefinder.enabled = false;
    let b = record(&off, 5);
    for (x, y) in a.iter().zip(&b) {
        assert!(x.range.is_some() && y.range.is_none());
        let strip = |r: &Readings| Readings {
            range: None,
            ..r.clone()
        };
        assert_eq!(strip(x), strip(y));
    }
}

#[test]
fn rtk_is_centimetres_and_the_standard_receiver_stays_the_default() {
    let standard: GnssParams = toml::from_str("").unwrap();
    assert_eq!(standard, GnssParams::default());
    assert_eq!(standard.kind, GnssKind::Standard);
    let rtk: GnssParams = toml::from_str("kind = \"rtk\"\n").unwrap();
    assert_eq!(rtk, GnssParams::rtk());
    // A key given overrides the kind's default.
    let mine: GnssParams = toml::from_str("kind = \"rtk\"\npos_markov_h_m = 0.05\n").unwrap();
    assert_eq!(mine.pos_markov_h_m, 0.05);
    assert_eq!(mine.pos_markov_v_m, rtk.pos_markov_v_m);
    // The position error over 400 fixes (80 s, about 1.3 τ: the wander is
    // correlated, so only its size is checked: under 4 σ of the class).
    let mut g = Gnss::new(&rtk, 3);
    let mut worst = Vector3::<f64>::zeros();
    for k in 0..4000 {
        let truth = at(k as f64 * 0.02, 10.0, q_nose_down());
        if let Some(f) = g.sample(&truth) {
            worst = worst.sup(&(f.p_ned - truth.p_ned).abs());
        }
    }
    assert!(worst.x < 4.0 * 0.021 && worst.y < 4.0 * 0.021, "{worst}");
    assert!(worst.z < 4.0 * 0.041 && worst.norm() > 0.001, "{worst}");
}

/// `hover.toml` with `extra` appended, refused at the last line of `extra`.
fn refused(extra: &str, needles: &[&str]) {
    let base = common::mission_text("hover.toml");
    let src = format!("{base}\n{extra}");
    let line = src.lines().count();
    let err = match vskye_core::mission::Mission::from_toml(&src, "bad.toml", None) {
        Ok(_) => panic!("accepted: {extra}"),
        Err(e) => e,
    };
    assert_eq!(err.line, Some(line), "{extra}: {err}");
    let text = err.to_string();
    assert!(text.starts_with(&format!("bad.toml:{line}:")), "{text}");
    for n in needles {
        assert!(text.contains(n), "`{n}` missing from: {text}");
    }
}

#[test]
fn a_misspelt_rangefinder_key_is_located_and_the_right_ones_listed() {
    refused(
        "[sensors.rangefinder]\nrange_max_m = 20.0\n",
        &["range_max_m", "max_range_m"],
    );
}

#[test]
fn a_negative_rangefinder_noise_is_located() {
    refused(
        "[sensors.rangefinder]\nnoise_m = -0.02\n",
        &["sensors.rangefinder.noise_m", "≥ 0"],
    );
}

#[test]
fn a_rangefinder_range_that_ends_before_it_starts_is_located() {
    refused(
        "[sensors.rangefinder]\nmin_range_m = 0.5\nmax_range_m = 0.3\n",
        &["sensors.rangefinder.max_range_m", "min_range_m"],
    );
}

#[test]
fn a_rangefinder_incidence_of_90_degrees_is_located() {
    refused(
        "[sensors.rangefinder]\nmax_incidence_deg = 90.0\n",
        &["sensors.rangefinder.max_incidence_deg", "(0, 90)"],
    );
}

#[test]
fn a_rangefinder_switch_that_is_not_a_bool_is_located() {
    refused("[sensors.rangefinder]\nenabled = \"yes\"\n", &["enabled"]);
}

#[test]
fn an_unknown_gnss_kind_is_located_and_the_kinds_listed() {
    refused(
        "[sensors.gnss]\nkind = \"ppk\"\n",
        &["ppk", "standard", "rtk"],
    );
}

#[test]
fn a_bad_estimator_height_key_or_value_is_located() {
    refused(
        "[estimator.height]\nmax_tilt_deg = 0.0\n",
        &["estimator.height.max_tilt_deg"],
    );
    refused(
        "[estimator.height]\nclearance_m = 0.3\n",
        &["clearance_m", "ground_clearance_m"],
    );
}

#[test]
fn check_describes_the_rangefinder_and_the_gnss_class() {
    let mut c = SensorsConfig {
        enabled: true,
        ..Default::default()
    };
    let text = c.describe();
    assert!(
        text.contains("rangefinder 100 Hz along +X_B") && text.contains("0.1-12 m"),
        "{text}"
    );
    assert!(text.contains("standard receiver"), "{text}");
    c.rangefinder.enabled = false;
    c.gnss = GnssParams::rtk();
    let text = c.describe();
    assert!(text.contains("rangefinder: off"), "{text}");
    assert!(text.contains("RTK fixed solution"), "{text}");
}

/// A landing on sensors from a 12 m hover over the pad in 8 m/s of wind
/// from `from_deg` and light turbulence, the wind laws on, the barometer
/// stepped 1 m high at 1 s (the navigation altitude then reads ~1 m above
/// the truth, as the baro drift left it at the end of the windy cycle).
fn landing(from_deg: f64, rangefinder: bool) -> String {
    let (s, c) = from_deg.to_radians().sin_cos();
    format!(
        "duration = 60\nseed = 2\n[initial]\nkind = \"hover\"\nposition_ned = [0.0, 0.0, -12.0]\n\
         [wind]\nvelocity_ned = [{}, {}, 0.0]\nturbulence = \"light\"\n\
         [controller.wind]\nenabled = true\n\
         [sensors]\nenabled = true\n[sensors.rangefinder]\nenabled = {rangefinder}\n\
         [[faults]]\nt_s = 1.0\nkind = \"baro_step\"\nvalue = 1.0\n\
         [[phases]]\nkind = \"vtol\"\nwaypoints = [{{ position_ned = [0.0, 0.0, -12.0], hold_s = 6.0 }}]\n\
         [[phases]]\nkind = \"land\"\n",
        -8.0 * c,
        -8.0 * s
    )
}

/// (outcome, first contact: speed m/s, lean °, estimated − true height m;
/// the largest lean reference per axis (°) below 0.45 m true height).
fn touch_down(src: &str) -> (Outcome, f64, f64, f64, f64) {
    let f = fly_text(src);
    let cap = f
        .samples
        .iter()
        .filter(|s| s.mode == Mode::Landing && s.state.p_ned.z > -0.45)
        .flat_map(|s| [s.refs.theta_v, s.refs.psi_v])
        .map(|r| {
            r.expect("the VTOL cascade's lean references")
                .abs()
                .to_degrees()
        })
        .fold(0.0, f64::max);
    let i = f
        .samples
        .iter()
        .position(|s| s.on_ground || s.mode == Mode::Crashed)
        .expect("it comes down");
    let (before, at): (&Sample, &Sample) = (&f.samples[i - 1], &f.samples[i]);
    let v = vertical_from_quat(&at.state.attitude());
    let e = before.sensed.as_ref().expect("on sensors");
    let est = e.height_agl_m.unwrap_or(-e.p_ned.z);
    let speed = f.report.touchdowns.first().copied().unwrap_or(f64::NAN);
    (
        f.report.outcome,
        speed,
        v.theta_v.hypot(v.psi_v).to_degrees(),
        est + before.state.p_ned.z,
        cap,
    )
}

#[test]
fn the_rangefinder_gives_the_landing_its_height_in_wind() {
    for from in [90.0, 225.0] {
        let (outcome, speed, lean, err, cap) = touch_down(&landing(from, true));
        println!(
            "from {from}°, rangefinder: {outcome:?}, {speed:.2} m/s, lean {lean:.1}°, \
             height error {err:+.2} m, lean references ≤ {cap:.1}° below 0.45 m"
        );
        assert_eq!(outcome, Outcome::Completed, "from {from}°");
        assert!(speed <= 1.5, "from {from}°: {speed} m/s");
        // The 20° lean cap below 0.5 m acted: the height was known to cm.
        assert!(err.abs() < 0.1, "from {from}°: {err} m");
        assert!(lean < 35.0, "from {from}°: {lean}°");
        assert!(cap <= 20.0 + 1e-9, "from {from}°: {cap}°");
        // Without it the landing judged the height 1 m too high, and the
        // lean was not capped.
        let (outcome, speed, lean, err, cap) = touch_down(&landing(from, false));
        println!(
            "from {from}°, without: {outcome:?}, {speed:.2} m/s, lean {lean:.1}°, \
             height error {err:+.2} m, lean references ≤ {cap:.1}° below 0.45 m"
        );
        assert!(err > 0.8, "from {from}°: {err} m");
        assert!(cap > 20.0, "from {from}°: {cap}°");
    }
}

/// A 3 s hover on sensors at `height_m` over the pad, as a mission file.
fn hover_file(dir: &std::path::Path, height_m: f64) -> std::path::PathBuf {
    let path = dir.join(format!("hover-{height_m}.toml"));
    let src = format!(
        "duration = 3\n[sensors]\nenabled = true\n{}{}",
        common::text::hover_at(-height_m),
        common::text::hold(3.0, -height_m)
    );
    std::fs::write(&path, src).unwrap();
    path
}

#[test]
fn the_csv_carries_the_reading_and_check_describes_the_sensor() {
    let dir = tempfile::tempdir().unwrap();
    let low = hover_file(dir.path(), 5.0);
    let check = common::cli::run_ok(common::cli::bin().arg("check").arg(&low));
    assert!(check.contains("rangefinder 100 Hz along +X_B"), "{check}");
    assert!(check.contains("height: rangefinder less 0.25 m"), "{check}");
    let mut cmd = common::cli::bin();
    cmd.arg(&low).arg("--fast");
    let (_, csv) = common::cli::with_csv(cmd, &dir.path().join("low.csv"));
    // Appended after `faults`: the columns before it keep their places.
    assert_eq!(csv.col("range_m"), csv.col("faults") + 1);
    let rows = csv.floats(["z", "q0", "q1", "q2", "q3", "range_m"]);
    assert_eq!(rows.len(), 151, "a reading every control step");
    // Hovering about 5 m up: the true height along the beam (its cosine
    // from down, 2 (q1 q3 − q0 q2), of the true attitude) plus the mount's
    // 0.25 m, within 4 σ of the noise.
    for [z, q0, q1, q2, q3, range] in rows {
        let cos_down = 2.0 * (q1 * q3 - q0 * q2);
        let want = -z / cos_down + 0.25;
        assert!((range - want).abs() < 0.08, "{range} against {want}");
    }
    // Out of range at 30 m: the column stays empty.
    let high = hover_file(dir.path(), 30.0);
    let mut cmd = common::cli::bin();
    cmd.arg(&high).arg("--fast");
    let (_, csv) = common::cli::with_csv(cmd, &dir.path().join("high.csv"));
    assert!(csv.rows.iter().all(|r| r[csv.col("range_m")].is_empty()));
}
