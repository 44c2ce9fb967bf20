//! Sensor statistics against their parameters (long static runs, many
//! seeds), rates, GNSS latency, what the nose pitot reads on a
//! tail-sitter, determinism and stream independence, configuration
//! errors. Statistical tolerances are 3-4 predicted standard deviations
//! of the estimator used (stated at each test).

use nalgebra::{UnitQuaternion, Vector3};
use vskye_core::frames::q_nose_down;
use vskye_core::sensors::baro::isa_altitude_m;
use vskye_core::sensors::{
    Barometer, Gnss, Imu, Magnetometer, Pitot, Readings, SensorSuite, SensorsConfig, Truth,
    GRAVITY_M_S2,
};

fn still(t: f64, q: UnitQuaternion<f64>, p_ned: Vector3<f64>) -> Truth {
    Truth {
        t_s: t,
        p_ned,
        v_body: Vector3::zeros(),
        q,
        w_body: Vector3::zeros(),
        f_body: q.inverse_transform_vector(&Vector3::new(0.0, 0.0, -GRAVITY_M_S2)),
        v_air_body: Vector3::zeros(),
    }
}

fn hover(t: f64) -> Truth {
    still(t, q_nose_down(), Vector3::new(0.0, 0.0, -100.0))
}

fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

/// Only white noise: bias, random walk and scale off.
fn white_only() -> SensorsConfig {
    let mut c = SensorsConfig::default();
    c.gyro.bias_sigma = 0.0;
    c.gyro.bias_random_walk = 0.0;
    c.accel.bias_sigma = 0.0;
    c.accel.bias_random_walk = 0.0;
    c
}

#[test]
fn imu_white_noise_matches_the_density() {
    let c = white_only();
    let mut imu = Imu::new(&c.gyro, &c.accel, c.imu_rate_hz, 1, 3);
    let n = 100_000;
    let (mut g, mut a) = (vec![Vec::new(); 3], vec![Vec::new(); 3]);
    let tr = hover(0.0);
    let f = tr.f_body;
    for k in 0..n {
        let s = imu
            .sample(&Truth {
                t_s: k as f64 / c.imu_rate_hz,
                ..tr
            })
            .unwrap();
        for i in 0..3 {
            g[i].push(s.gyro_rad_s[i]);
            a[i].push(s.accel_m_s2[i] - f[i]);
        }
    }
    // Per-sample σ = D √(f_s/2); sample σ has relative std 1/√(2N) = 0.22 %.
    let tol = 4.0 / (2.0 * n as f64).sqrt();
    let sg = c.gyro.noise_density * (c.imu_rate_hz / 2.0).sqrt();
    let sa = c.accel.noise_density * (c.imu_rate_hz / 2.0).sqrt();
    for i in 0..3 {
        let (mg, dg) = mean_std(&g[i]);
        let (ma, da) = mean_std(&a[i]);
        assert!((dg / sg - 1.0).abs() < tol, "gyro axis {i}: {dg} vs {sg}");
        assert!((da / sa - 1.0).abs() < tol, "accel axis {i}: {da} vs {sa}");
        assert!(mg.abs() < 4.0 * sg / (n as f64).sqrt());
        assert!(ma.abs() < 4.0 * sa / (n as f64).sqrt());
    }
    // Allan deviation at τ = 1 s (non-overlapping clusters of f_s samples)
    // is D/√2 for one-sided density D (atmosphere-sensors-notes §2.1).
    // 400 clusters per axis, 3 axes: relative error ≈ 1/√(2·1197) = 2 %.
    let m = c.imu_rate_hz as usize;
    let mut sum = 0.0;
    let mut count = 0;
    for axis in &g {
        let means: Vec<f64> = axis
            .chunks_exact(m)
            .map(|c| c.iter().sum::<f64>() / m as f64)
            .collect();
        for w in means.windows(2) {
            sum += 0.5 * (w[1] - w[0]).powi(2);
            count += 1;
        }
    }
    let adev = (sum / count as f64).sqrt();
    let expect = c.gyro.noise_density / 2f64.sqrt();
    assert!(
        (adev / expect - 1.0).abs() < 0.08,
        "Allan {adev} vs {expect}"
    );
}

#[test]
fn averaged_imu_delivers_the_mean_of_its_samples() {
    // Mean of 5 at 250 Hz: one sample per 20 ms, noise σ/√5, and the
    // bias walk over 2 s as in raw mode.
    let mut c = white_only();
    c.imu_average = 5;
    let mut imu = Imu::new(&c.gyro, &c.accel, c.imu_rate_hz, 5, 3);
    let mut g = vec![];
    let n = 100_000;
    let w = Vector3::new(0.1, 0.2, 0.3);
    let mut delivered = 0;
    for k in 0..n {
        let tr = Truth {
            t_s: k as f64 / c.imu_rate_hz,
            // A rate that changes within the average: its mean is read.
            w_body: w * (k % 5) as f64,
            ..hover(0.0)
        };
        if let Some(s) = imu.sample(&tr) {
            delivered += 1;
            assert!((s.dt_s - 0.02).abs() < 1e-15);
            g.push(s.gyro_rad_s.x - 0.2);
        }
    }
    assert_eq!(delivered, n / 5);
    let sigma = c.gyro.noise_density * (c.imu_rate_hz / 2.0).sqrt() / 5f64.sqrt();
    let (m, s) = mean_std(&g);
    assert!(
        (s / sigma - 1.0).abs() < 4.0 / (2.0 * g.len() as f64).sqrt(),
        "{s} vs {sigma}"
    );
    assert!(m.abs() < 4.0 * sigma / (g.len() as f64).sqrt());
    let mut c = SensorsConfig::default();
    c.gyro.bias_random_walk = 2e-3;
    let mut d = vec![];
    for seed in 0..300 {
        let mut imu = Imu::new(&c.gyro, &c.accel, c.imu_rate_hz, 5, seed);
        let b0 = imu.gyro.bias();
        for k in 0..500 {
            imu.sample(&Truth {
                t_s: k as f64 / 250.0,
                ..hover(0.0)
            });
        }
        d.extend((imu.gyro.bias() - b0).iter().copied());
    }
    let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
    assert!((rms / (2e-3 * 2f64.sqrt()) - 1.0).abs() < 0.08, "{rms}");
}

#[test]
fn next_due_says_when_sampling_matters() {
    let c = SensorsConfig::default();
    let mut suite = SensorSuite::new(&c, 1);
    let mut r = Readings::default();
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        let due = t >= suite.next_due_s();
        let before = r.clone();
        suite.sample(&hover(t), &mut r);
        // Nothing arrives at substeps before the announced instant.
        if !due {
            assert_eq!(before, r, "at {t}");
        }
    }
}

#[test]
fn imu_bias_turn_on_spread_and_random_walk_growth() {
    let mut c = SensorsConfig::default();
    c.gyro.bias_random_walk = 2e-3;
    c.accel.bias_random_walk = 5e-3;
    let seeds = 300;
    let steps = 500; // 2 s at 250 Hz: 100 walk steps
    let t_end = steps as f64 / c.imu_rate_hz;
    let (mut b0g, mut dbg, mut b0a, mut dba) = (vec![], vec![], vec![], vec![]);
    let tr = hover(0.0);
    for seed in 0..seeds {
        let mut imu = Imu::new(&c.gyro, &c.accel, c.imu_rate_hz, 1, seed);
        let (g0, a0) = (imu.gyro.bias(), imu.accel.bias());
        for k in 0..steps {
            imu.sample(&Truth {
                t_s: k as f64 / c.imu_rate_hz,
                ..tr
            });
        }
        for i in 0..3 {
            b0g.push(g0[i]);
            b0a.push(a0[i]);
            dbg.push(imu.gyro.bias()[i] - g0[i]);
            dba.push(imu.accel.bias()[i] - a0[i]);
        }
    }
    // 900 values each: relative std of σ̂ ≈ 1/√1800 = 2.4 %; tolerance 8 %.
    let check = |x: &[f64], expect: f64, what: &str| {
        let rms = (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
        assert!(
            (rms / expect - 1.0).abs() < 0.08,
            "{what}: {rms} vs {expect}"
        );
    };
    check(&b0g, c.gyro.bias_sigma, "gyro turn-on bias");
    check(&b0a, c.accel.bias_sigma, "accel turn-on bias");
    // Random walk: b(T) − b(0) has σ = K √T.
    check(
        &dbg,
        c.gyro.bias_random_walk * t_end.sqrt(),
        "gyro bias walk",
    );
    check(
        &dba,
        c.accel.bias_random_walk * t_end.sqrt(),
        "accel bias walk",
    );
}

#[test]
fn imu_reads_rate_specific_force_and_scale_error() {
    let mut c = white_only();
    c.gyro.scale_sigma = 0.01;
    let mut imu = Imu::new(&c.gyro, &c.accel, c.imu_rate_hz, 1, 9);
    let w = Vector3::new(0.3, -0.2, 1.0);
    let tr = Truth {
        w_body: w,
        ..hover(0.0)
    };
    let n = 5000;
    let mut sum = Vector3::zeros();
    let mut fsum = Vector3::zeros();
    for k in 0..n {
        let s = imu
            .sample(&Truth {
                t_s: k as f64 * 0.004,
                ..tr
            })
            .unwrap();
        sum += s.gyro_rad_s;
        fsum += s.accel_m_s2;
    }
    let expect = w + w.component_mul(&imu.gyro.scale());
    assert!((sum / n as f64 - expect).norm() < 1e-4);
    // Nose-down hover: the accelerometer reads (−g, 0, 0).
    assert!((fsum / n as f64 - Vector3::new(-GRAVITY_M_S2, 0.0, 0.0)).norm() < 1e-3);
    // Saturation at ±2000 °/s.
    let fast = Truth {
        w_body: Vector3::new(100.0, 0.0, 0.0),
        t_s: n as f64 * 0.004,
        ..tr
    };
    assert_eq!(imu.sample(&fast).unwrap().gyro_rad_s.x, c.gyro.range);
}

#[test]
fn baro_noise_drift_and_altitude() {
    let mut c = SensorsConfig::default();
    c.baro.drift_sigma_pa = 0.0;
    let mut baro = Barometer::new(&c.baro, 4);
    let n = 20_000;
    let mut alt = vec![];
    let mut p = vec![];
    for k in 0..n {
        let s = baro.sample(&hover(k as f64 * 0.02)).unwrap();
        alt.push(s.altitude_m);
        p.push(s.pressure_pa);
        assert_eq!(
            s.altitude_m,
            isa_altitude_m(s.pressure_pa, c.baro.ground_pressure_pa)
        );
    }
    let (ma, _) = mean_std(&alt);
    let (_, sp) = mean_std(&p);
    let tol = 4.0 / (2.0 * n as f64).sqrt();
    assert!((sp / c.baro.noise_pa - 1.0).abs() < tol, "{sp}");
    // 100 m up; 1.2 Pa ≈ 0.1 m per sample, averaged over 20 000.
    assert!((ma - 100.0).abs() < 0.01, "{ma}");

    // Gauss-Markov drift: stationary σ and correlation e^(−1) after τ,
    // over 400 seeds (std of the correlation estimate ≈ (1 − ρ²)/√400 =
    // 0.043; tolerance 0.15; σ̂ relative std 3.5 %, tolerance 12 %).
    let mut c = SensorsConfig::default();
    c.baro.drift_tau_s = 4.0;
    let lag = (c.baro.drift_tau_s * c.baro.rate_hz) as usize;
    let (mut d0, mut d1) = (vec![], vec![]);
    for seed in 0..400 {
        let mut b = Barometer::new(&c.baro, seed);
        d0.push(b.drift_pa());
        for k in 0..lag {
            b.sample(&hover(k as f64 * 0.02));
        }
        d1.push(b.drift_pa());
    }
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let (s0, s1) = (rms(&d0), rms(&d1));
    assert!((s0 / c.baro.drift_sigma_pa - 1.0).abs() < 0.12, "{s0}");
    assert!((s1 / c.baro.drift_sigma_pa - 1.0).abs() < 0.12, "{s1}");
    let rho = d0.iter().zip(&d1).map(|(a, b)| a * b).sum::<f64>() / (400.0 * s0 * s1);
    assert!((rho - (-1f64).exp()).abs() < 0.15, "{rho}");
}

fn moving(t: f64) -> Truth {
    let v = Vector3::new(3.0, -2.0, -1.0);
    Truth {
        p_ned: Vector3::new(0.0, 0.0, -50.0) + v * t,
        v_body: v,
        q: UnitQuaternion::identity(),
        ..hover(t)
    }
}

#[test]
fn gnss_latency_and_rate_are_exactly_as_set() {
    let mut c = SensorsConfig::default();
    let g = &mut c.gnss;
    g.pos_noise_m = 0.0;
    g.pos_markov_h_m = 0.0;
    g.pos_markov_v_m = 0.0;
    g.vel_noise_h_m_s = 0.0;
    g.vel_noise_v_m_s = 0.0;
    let mut gnss = Gnss::new(&c.gnss, 1);
    let mut fixes = vec![];
    for k in 0..=10_000 {
        let t = k as f64 * 1e-3;
        if let Some(f) = gnss.sample(&moving(t)) {
            assert!((f.t_s - t).abs() < 1e-12, "delivered when due");
            fixes.push(f);
        }
    }
    // Measured at 0, 0.2, …, 9.8 s; delivered 0.12 s later (≤ 9.92 s).
    assert_eq!(fixes.len(), 50);
    for (i, f) in fixes.iter().enumerate() {
        assert!((f.t_meas_s - 0.2 * i as f64).abs() < 1e-9);
        assert!((f.t_s - f.t_meas_s - c.gnss.latency_s).abs() < 1e-9);
        let then = moving(f.t_meas_s);
        assert!(
            (f.p_ned - then.p_ned).norm() < 1e-9,
            "the fix is the state at t − latency"
        );
        assert!((f.p_ned - moving(f.t_s).p_ned).norm() > 0.4);
        assert!((f.v_ned - then.v_ned()).norm() < 1e-12);
    }
}

#[test]
fn gnss_noise_matches_its_parameters() {
    let mut c = SensorsConfig::default();
    c.gnss.pos_markov_h_m = 0.0;
    c.gnss.pos_markov_v_m = 0.0;
    c.gnss.pos_noise_m = 0.5;
    let mut gnss = Gnss::new(&c.gnss, 2);
    let (mut pe, mut vh, mut vv) = (vec![], vec![], vec![]);
    // Called every 10 ms: every measurement and delivery instant is on it.
    for k in 0..=200_000u64 {
        let t = k as f64 * 1e-2;
        let tr = moving(t);
        if let Some(f) = gnss.sample(&tr) {
            let then = moving(f.t_meas_s);
            let dp = f.p_ned - then.p_ned;
            let dv = f.v_ned - then.v_ned();
            pe.extend([dp.x, dp.y, dp.z]);
            vh.extend([dv.x, dv.y]);
            vv.push(dv.z);
        }
    }
    // 10 000 fixes: relative std of σ̂ ≤ 1/√(2·10⁴) = 0.7 %; tolerance 3 %.
    assert!((mean_std(&pe).1 / 0.5 - 1.0).abs() < 0.03);
    assert!((mean_std(&vh).1 / c.gnss.vel_noise_h_m_s - 1.0).abs() < 0.03);
    assert!((mean_std(&vv).1 / c.gnss.vel_noise_v_m_s - 1.0).abs() < 0.03);
    // The Gauss-Markov wander: stationary σ over 500 receivers (relative
    // std ≈ 1/√2000 over N, E pooled: 2.2 %; tolerance 8 %).
    let c = SensorsConfig::default();
    let mut h = vec![];
    let mut v = vec![];
    for seed in 0..500 {
        let e = Gnss::new(&c.gnss, seed).markov_error_ned();
        h.extend([e.x, e.y]);
        v.push(e.z);
    }
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    assert!((rms(&h) / c.gnss.pos_markov_h_m - 1.0).abs() < 0.08);
    assert!((rms(&v) / c.gnss.pos_markov_v_m - 1.0).abs() < 0.12);
}

#[test]
fn magnetometer_reads_the_field_in_body_axes() {
    let c = SensorsConfig::default();
    let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.7) * q_nose_down();
    let mut mag = Magnetometer::new(&c.mag, 5);
    let expect = q.inverse_transform_vector(&Vector3::from(c.mag.field_ned_ut));
    let n = 20_000;
    let mut e = vec![Vec::new(); 3];
    for k in 0..n {
        let s = mag
            .sample(&still(k as f64 * 0.02, q, Vector3::zeros()))
            .unwrap();
        for i in 0..3 {
            e[i].push(s.field_body_ut[i] - expect[i]);
        }
    }
    let tol = 4.0 / (2.0 * n as f64).sqrt();
    for axis in &e {
        let (m, s) = mean_std(axis);
        assert!((s / c.mag.noise_ut - 1.0).abs() < tol);
        assert!(m.abs() < 4.0 * c.mag.noise_ut / (n as f64).sqrt());
    }
}

/// Mean Δp and the fraction of samples that give airspeed > 0, for a
/// nose-down aircraft with the given air velocity (NED, still air).
fn pitot_in_hover(v_ned: Vector3<f64>) -> (f64, f64, f64) {
    let c = SensorsConfig::default();
    let mut pitot = Pitot::new(&c.pitot, 6);
    let q = q_nose_down();
    let v_body = q.inverse_transform_vector(&v_ned);
    let n = 5000;
    let (mut dp, mut pos, mut v) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let tr = Truth {
            v_body,
            v_air_body: v_body,
            ..still(k as f64 * 0.02, q, Vector3::zeros())
        };
        let s = pitot.sample(&tr).unwrap();
        dp += s.dp_pa;
        let a = s.airspeed_m_s(1.225);
        v += a;
        if a > 0.0 {
            pos += 1.0;
        }
    }
    (dp / n as f64, pos / n as f64, v / n as f64)
}

#[test]
fn pitot_in_hover_reads_the_vertical_air_speed_and_nothing_else() {
    // Still: Δp is noise around 0 (σ 1 Pa; mean of 5000 within 4σ/√n).
    let (dp, _, v) = pitot_in_hover(Vector3::zeros());
    assert!(dp.abs() < 4.0 / 5000f64.sqrt(), "{dp}");
    // Half the samples are negative (airspeed 0), the rest read noise:
    // √(2|n|/ρ) averages ≈ 0.8 m/s for σ 1 Pa.
    assert!(v < 1.0, "{v}");
    // Descending at 3 m/s, nose down: the air meets the nose, ½ρV² = 5.5 Pa.
    let (dp, pos, v) = pitot_in_hover(Vector3::new(0.0, 0.0, 3.0));
    assert!((dp - 0.5 * 1.225 * 9.0).abs() < 0.1, "{dp}");
    assert!(pos > 0.99 && (v - 3.0).abs() < 0.1, "{pos} {v}");
    // Climbing at 3 m/s: flow from behind, Δp negative, airspeed 0.
    let (dp, pos, _) = pitot_in_hover(Vector3::new(0.0, 0.0, -3.0));
    assert!((dp + 0.5 * 1.225 * 9.0).abs() < 0.1, "{dp}");
    assert!(pos < 0.01, "{pos}");
    // Drifting 5 m/s sideways: flow across the probe reads nothing.
    let (dp, _, _) = pitot_in_hover(Vector3::new(5.0, 0.0, 0.0));
    assert!(dp.abs() < 0.1, "{dp}");
}

#[test]
fn pitot_in_level_flight_reads_the_airspeed() {
    let c = SensorsConfig::default();
    let mut pitot = Pitot::new(&c.pitot, 8);
    let v = Vector3::new(15.0, 0.0, 0.7);
    let mut sum = vec![];
    for k in 0..5000 {
        let tr = Truth {
            v_body: v,
            v_air_body: v,
            ..still(
                k as f64 * 0.02,
                UnitQuaternion::identity(),
                Vector3::zeros(),
            )
        };
        sum.push(pitot.sample(&tr).unwrap().airspeed_m_s(1.225));
    }
    let (m, s) = mean_std(&sum);
    // Reads the nose component (15 m/s, not |v| = 15.016); σ = σ_Δp/(ρV).
    assert!((m - 15.0).abs() < 0.01, "{m}");
    assert!((s / (1.0 / (1.225 * 15.0)) - 1.0).abs() < 0.1, "{s}");
}

#[test]
fn every_sensor_runs_at_its_rate() {
    let c = SensorsConfig {
        imu_average: 1,
        ..SensorsConfig::default()
    };
    let mut suite = SensorSuite::new(&c, 1);
    let mut r = Readings::default();
    let (mut imu, mut mag, mut baro, mut gnss, mut pitot) = (0, 0, 0, 0, 0);
    for k in 0..10_000 {
        suite.sample(&hover(k as f64 * 1e-3), &mut r);
        imu += r.imu.len();
        mag += r.mag.is_some() as usize;
        baro += r.baro.is_some() as usize;
        gnss += r.gnss.is_some() as usize;
        pitot += r.pitot.is_some() as usize;
        r.clear();
    }
    // 10 s from t = 0 (the last sub-step is 9.999 s).
    assert_eq!(imu, 2500);
    // Averaged (the default): one per 20 ms.
    let mut suite = SensorSuite::new(&SensorsConfig::default(), 1);
    let mut n = 0;
    for k in 0..10_000 {
        suite.sample(&hover(k as f64 * 1e-3), &mut r);
        n += r.imu.len();
        r.clear();
    }
    assert_eq!(n, 500);
    assert_eq!((mag, baro, pitot), (500, 500, 500));
    // Measured at 0 … 9.8 s, the last delivered at 9.92 s.
    assert_eq!(gnss, 50);
}

fn record(c: &SensorsConfig, seed: u64) -> Vec<Readings> {
    let mut suite = SensorSuite::new(c, seed);
    let mut out = vec![];
    let mut r = Readings::default();
    for k in 0..2000 {
        suite.sample(&moving(k as f64 * 1e-3), &mut r);
        if k % 20 == 19 {
            out.push(std::mem::take(&mut r));
        }
    }
    out
}

#[test]
fn seeded_deterministic_and_streams_independent() {
    let c = SensorsConfig::default();
    let a = record(&c, 42);
    assert_eq!(a, record(&c, 42));
    assert_ne!(a, record(&c, 43));
    // Retuning the magnetometer and baro leaves the IMU, GNSS and pitot
    // bit for bit as they were.
    let mut d = c.clone();
    d.mag.noise_ut = 3.0;
    d.baro.drift_sigma_pa = 0.0;
    let b = record(&d, 42);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.imu, y.imu);
        assert_eq!(x.gnss, y.gnss);
        assert_eq!(x.pitot, y.pitot);
    }
    assert_ne!(a.last().unwrap().mag, b.last().unwrap().mag);
}

#[test]
fn config_parses_and_bad_keys_and_values_are_located() {
    let c: SensorsConfig = toml::from_str(
        "enabled = true\nimu_rate_hz = 500\n[gyro]\nnoise_density = 1e-3\n[gnss]\nrate_hz = 10\n",
    )
    .unwrap();
    assert!(c.enabled && c.imu_rate_hz == 500.0 && c.gnss.rate_hz == 10.0);
    assert_eq!(c.gyro.noise_density, 1e-3);
    assert_eq!(c.accel, SensorsConfig::default().accel);
    let e = toml::from_str::<SensorsConfig>("[gyro]\nnoise = 1\n").unwrap_err();
    assert!(e.to_string().contains("noise"), "{e}");
    let c: SensorsConfig = toml::from_str("[pitot]\nnoise_pa = -1\n[mag]\nrate_hz = 0\n").unwrap();
    let p = vskye_core::problem::Validate::problems(&c, "sensors");
    assert_eq!(p.len(), 2);
    assert_eq!(p[0].path, "sensors.mag.rate_hz");
    assert_eq!(p[1].path, "sensors.pitot.noise_pa");
    assert!(p[1].message.contains("-1"));
    let text = SensorsConfig { enabled: true, ..c }.describe();
    assert!(text.contains("gnss 5 Hz, latency 0.12 s"), "{text}");
    assert!(SensorsConfig::default().describe().contains("off"));
}

#[test]
fn a_block_sample_is_the_averaged_sample_of_the_same_draws() {
    // Called once per 20 ms with the period's mean truth, the IMU delivers
    // what the mean of its 5 raw instants gives: same noise draws, same
    // bias walk, the same 20 ms interval.
    let c = SensorsConfig::default();
    let mut by_instant = Imu::new(&c.gyro, &c.accel, c.imu_rate_hz, 5, 9);
    let mut by_block = Imu::new(&c.gyro, &c.accel, c.imu_rate_hz, 5, 9);
    let w = Vector3::new(0.3, -0.2, 0.1);
    let truth = |t_s: f64| Truth {
        t_s,
        w_body: w,
        ..hover(0.0)
    };
    let mut delivered = 0;
    for k in 1..=5000 {
        let t_s = k as f64 * 0.004;
        let a = by_instant.sample(&truth(t_s));
        if k % 5 == 0 {
            let b = by_block.sample_block(&truth(t_s)).expect("due every 20 ms");
            let a = a.expect("the fifth instant delivers");
            assert!((b.dt_s - 0.02).abs() < 1e-15 && b.t_s == a.t_s);
            assert!((b.gyro_rad_s - a.gyro_rad_s).norm() < 1e-15);
            assert!((b.accel_m_s2 - a.accel_m_s2).norm() < 1e-14);
            delivered += 1;
        }
    }
    assert_eq!(delivered, 1000);
    assert_eq!(by_block.gyro.bias(), by_instant.gyro.bias());
    // Not due again at the same instant.
    assert!(by_block.sample_block(&truth(20.0)).is_none());
}
