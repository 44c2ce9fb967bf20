//! The whole flight on sensors and the estimator (`[sensors] enabled =
//! true`): the paper mission with a back-transition and a landing
//! (`missions/paper-sensors.toml`) completes on estimates for several
//! seeds; the estimate differs from the truth (the noise reaches the
//! loops) and stays within bounds set by the sensors' own error budget,
//! per flight mode; sensors off leaves a flight bit-identical; bad sensor
//! keys and values are located errors. Run with `--nocapture` for the
//! per-mode error tables.

mod common;

use common::flight::{fly, report_of};
use common::text::edit;
use vskye_core::metrics::RmsMax;
use vskye_core::mission::Mission;
use vskye_core::sensors::GnssParams;
use vskye_core::sim::{Outcome, Report, Simulation};
use vskye_core::telemetry::{EventKind, Mode};

fn paper_sensors(seed: u64, attitude: &str) -> Mission {
    let src = edit(
        &common::mission_text("paper-sensors.toml"),
        &[
            ("seed = 1\n", &format!("seed = {seed}\n")),
            (
                "attitude = \"aided\"",
                &format!("attitude = \"{attitude}\""),
            ),
        ],
    );
    common::mission_str(&src)
}

#[test]
fn paper_mission_completes_on_estimates_for_several_seeds() {
    let reports: Vec<(u64, Report)> = std::thread::scope(|sc| {
        let hs: Vec<_> = [1u64, 2, 3]
            .into_iter()
            .map(|seed| sc.spawn(move || (seed, report_of(paper_sensors(seed, "aided")))))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    // Bounds from the sensors' error budget: the GNSS position error is a
    // Gauss-Markov process of σ_h per horizontal axis, so the horizontal
    // distance error is ≈ σ_h √2 RMS; a phase may sit at up to 3 σ of it
    // for its whole length and reach 4 σ at worst. Altitude: the baro drift
    // (6 Pa ≈ 0.5 m, σ) at 3 σ RMS, 5 σ worst.
    let sh = GnssParams::default().pos_markov_h_m * 2f64.sqrt();
    for (seed, r) in &reports {
        println!("seed {seed}:\n{}", r.summary());
        assert_eq!(r.outcome, Outcome::Completed, "seed {seed}: {:?}", r.crash);
        assert!(r.waypoints.iter().all(|w| w.reached_s.is_some()));
        assert_eq!(r.transitions.len(), 2, "seed {seed}");
        let (tr, bt) = (&r.transitions[0], &r.transitions[1]);
        assert!(tr.completed_s.is_some() && bt.completed_s.is_some());
        assert!(
            tr.altitude_loss_m < 1.5 && tr.duration_s.unwrap() < 4.0,
            "seed {seed}: transition lost {} m in {:?} s",
            tr.altitude_loss_m,
            tr.duration_s
        );
        assert!(bt.altitude_loss_m < 1.5, "seed {seed}");
        assert!(
            !r.touchdowns.is_empty() && r.touchdowns.iter().all(|&v| v < 1.5),
            "seed {seed}: touchdowns {:?} (crash above 3 m/s)",
            r.touchdowns
        );
        let circuit = r
            .phases
            .iter()
            .find(|p| p.name.starts_with("circuit"))
            .unwrap();
        let var = |n: &str| circuit.variables.iter().find(|v| v.name == n).unwrap();
        assert!(var("airspeed").max_abs_error < 1.0, "seed {seed}");
        assert!(var("altitude").max_abs_error < 3.0, "seed {seed}");

        let est = r.estimation.as_ref().expect("sensors on: estimation table");
        let modes: Vec<Mode> = est.iter().map(|e| e.mode).collect();
        for m in [
            Mode::Takeoff,
            Mode::Vtol,
            Mode::Transition,
            Mode::FixedWing,
            Mode::BackTransition,
            Mode::Landing,
        ] {
            assert!(modes.contains(&m), "seed {seed}: no {m} steps");
        }
        for e in est.iter().filter(|e| e.steps >= 50) {
            let what = format!("seed {seed}, {}: {e:?}", e.mode);
            // Noise really reaches the loops.
            assert!(
                e.attitude_deg.rms > 0.1 && e.horizontal_m.rms > 0.1,
                "{what}"
            );
            assert!(e.velocity_m_s.rms > 0.01, "{what}");
            assert!(
                e.attitude_deg.rms < 2.5 && e.attitude_deg.max < 5.0,
                "{what}"
            );
            assert!(
                e.horizontal_m.rms < 3.0 * sh && e.horizontal_m.max < 4.0 * sh,
                "{what}"
            );
            assert!(e.altitude_m.rms < 1.5 && e.altitude_m.max < 2.5, "{what}");
            assert!(
                e.velocity_m_s.rms < 0.5 && e.velocity_m_s.max < 1.5,
                "{what}"
            );
            if let Some(RmsMax { rms, max }) = e.airspeed_m_s {
                assert!(rms < 0.3 && max < 1.0, "{what}");
            }
            if e.mode == Mode::FixedWing {
                assert!(e.airspeed_valid_fraction > 0.99, "{what}");
            }
            if matches!(e.mode, Mode::Vtol | Mode::Takeoff | Mode::Landing) {
                // Hover: the nose pitot reads the vertical air speed only.
                assert!(e.airspeed_valid_fraction < 0.05, "{what}");
            }
        }
    }
    // Different seeds, different flights.
    assert_ne!(reports[0].1.transitions, reports[1].1.transitions);
}

/// The landing on sensors touches down once: before the landing
/// controller, seeds 1, 3 and 4 hopped (touch-down while the collective,
/// with the estimate's noise, lifted a little more than the weight; lift-off
/// in the same control period; touch-down again). Near the ground the
/// landing now holds the lift to the weight, and its land detector ends
/// the flight: on the contact switch at once, or without one (`contact_switch
/// = false`) at rest on the estimate for the 0.5 s dwell.
#[test]
fn paper_sensors_touches_down_once_and_the_detector_lands_it() {
    let flights: Vec<(u64, bool, Report)> = std::thread::scope(|sc| {
        let hs: Vec<_> = [1u64, 2, 3]
            .into_iter()
            .flat_map(|seed| [(seed, true), (seed, false)])
            .map(|(seed, switch)| {
                sc.spawn(move || {
                    let mut m = paper_sensors(seed, "aided");
                    m.landing.contact_switch = switch;
                    (seed, switch, report_of(m))
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (seed, switch, r) in &flights {
        let what = format!("seed {seed}, contact switch {switch}");
        assert_eq!(r.outcome, Outcome::Completed, "{what}: {:?}", r.crash);
        assert_eq!(
            r.touchdowns.len(),
            1,
            "{what}: touchdowns {:?}",
            r.touchdowns
        );
        assert!(r.touchdowns[0] < 1.5, "{what}: {:?}", r.touchdowns);
        let at = |f: &dyn Fn(&EventKind) -> bool| {
            r.events
                .iter()
                .filter(|e| f(&e.kind))
                .map(|e| e.t)
                .collect::<Vec<f64>>()
        };
        let touchdown = at(&|k| matches!(k, EventKind::Touchdown { .. }))[0];
        let lift_offs = at(&|k| matches!(k, EventKind::LiftOff));
        assert!(
            lift_offs.iter().all(|&t| t < touchdown),
            "{what}: lift-offs {lift_offs:?}, touchdown at {touchdown} s"
        );
        let landed: Vec<&String> = r
            .events
            .iter()
            .filter_map(|e| match &e.kind {
                EventKind::Info { message } if message.starts_with("landed: ") => Some(message),
                _ => None,
            })
            .collect();
        assert_eq!(landed.len(), 1, "{what}");
        let landed_at =
            at(&|k| matches!(k, EventKind::Info { message } if message.starts_with("landed: ")))[0];
        if *switch {
            // The step after the contact, as before the landing controller.
            assert!(
                landed[0].contains("contact switch"),
                "{what}: {}",
                landed[0]
            );
            assert!(
                (landed_at - touchdown - 0.02).abs() < 1e-9,
                "{what}: landed at {landed_at} s"
            );
        } else {
            // The estimate's vertical speed settles, then the dwell.
            assert!(landed[0].contains("at rest"), "{what}: {}", landed[0]);
            let after = landed_at - touchdown;
            assert!(
                (0.5..2.0).contains(&after),
                "{what}: landed {after} s after the touchdown"
            );
        }
        println!(
            "{what}: touchdown {:.2} m/s at {touchdown} s, {} at {landed_at} s",
            r.touchdowns[0], landed[0]
        );
    }
}

/// The controllers fly on the estimate: the command (hence the
/// trajectory) departs from the flight on the true state.
#[test]
fn the_loops_read_the_estimate_not_the_truth() {
    let on = paper_sensors(1, "aided");
    let mut off = on.clone();
    off.sensors.enabled = false;
    let (mut a, mut b) = (Simulation::new(on).unwrap(), Simulation::new(off).unwrap());
    let mut differ = 0;
    for _ in 0..1500 {
        let (sa, sb) = (a.step().sample, b.step().sample);
        assert!(sb.sensed.is_none());
        let e = sa.sensed.expect("sensors on");
        if sa.step > 5 {
            assert!(e.valid, "aligned within the first periods");
        }
        if sa.cmd != sb.cmd {
            differ += 1;
        }
    }
    assert!(differ > 1400, "commands differ at {differ} of 1500 steps");
}

/// A mission with the sensor tables but `enabled = false` flies exactly
/// as one without them (the full golden check is tests/golden.rs).
#[test]
fn sensors_off_is_bit_identical() {
    let base = common::mission_text("vtol-steps.toml");
    let with = format!(
        "{base}\n[sensors]\nenabled = false\nimu_rate_hz = 500.0\n[sensors.gyro]\nnoise_density = 0.01\n[estimator]\nattitude = \"paper\"\n"
    );
    let run = |src: &str| {
        let mut m = common::mission_str(src);
        m.duration_s = Some(20.0);
        fly(m).samples
    };
    assert_eq!(run(&base), run(&with));
}

/// Same seed, same flight; the estimate is on every sample.
#[test]
fn deterministic_per_seed() {
    let run = |seed: u64| {
        let mut m = paper_sensors(seed, "aided");
        m.duration_s = Some(15.0);
        fly(m).samples
    };
    let (a, b, c) = (run(4), run(4), run(5));
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert!(a.iter().all(|s| s.sensed.is_some()));
}

/// The paper's complementary filter takes the accelerometer for gravity:
/// measured against the aided filter on the same flight (the figures are
/// in docs/sensors.md). It flies the take-off and the VTOL legs with a much
/// larger attitude error; the test states that ordering.
#[test]
fn paper_filter_against_aided_filter() {
    let fly_to = |kind: &str| {
        let mut m = paper_sensors(1, kind);
        m.duration_s = Some(150.0);
        report_of(m)
    };
    let (paper, aided) = (fly_to("paper"), fly_to("aided"));
    let vtol = |r: &Report| {
        r.estimation
            .as_ref()
            .unwrap()
            .iter()
            .find(|e| e.mode == Mode::Vtol)
            .unwrap()
            .clone()
    };
    let (p, a) = (vtol(&paper), vtol(&aided));
    println!("paper filter, VTOL: {p:?}\naided filter, VTOL: {a:?}");
    assert!(p.attitude_deg.rms > 3.0 * a.attitude_deg.rms);
}

fn load_err(extra: &str) -> String {
    let base = common::mission_text("hover.toml");
    let src = format!("{base}\n{extra}");
    match Mission::from_toml(&src, "bad.toml", None) {
        Ok(_) => panic!("accepted: {extra}"),
        Err(e) => {
            // Located on the offending line: the last line of `extra`.
            let line = e.line.and_then(|l| src.lines().nth(l - 1));
            assert_eq!(line, extra.lines().last(), "{e}");
            e.to_string()
        }
    }
}

#[test]
fn bad_sensor_keys_and_values_are_located() {
    let e = load_err("[sensors]\nenabled = true\n[sensors.gyro]\nnoise_density = -1.0\n");
    assert!(
        e.contains("sensors.gyro.noise_density") && e.contains("≥ 0"),
        "{e}"
    );
    let e = load_err("[sensors]\nenabled = true\n[sensors.gnss]\nlatency = 0.1\n");
    assert!(e.contains("latency") && e.contains("latency_s"), "{e}");
    let e = load_err("[sensors]\nimu_average = 0\n");
    assert!(e.contains("sensors.imu_average"), "{e}");
    let e = load_err("[estimator]\nattitude = \"kalman\"\n");
    assert!(e.contains("kalman") && e.contains("aided"), "{e}");
    let e = load_err("[estimator.nav]\nvertical_tau_s = 0.0\n");
    assert!(e.contains("estimator.nav.vertical_tau_s"), "{e}");
    let e = load_err("[sensors]\nenabled = \"yes\"\n");
    assert!(e.contains("enabled"), "{e}");
    let e = load_err("[estimator.flow]\ntau_s = -0.1\n");
    assert!(
        e.contains("estimator.flow.tau_s") && e.contains("≥ 0"),
        "{e}"
    );
    let e = load_err("[estimator.flow]\nsynthetic_aoa = true\n");
    assert!(
        e.contains("synthetic_aoa") && e.contains("synthetic_alpha"),
        "{e}"
    );
}

/// `missions/paper-sensors-turbulent.toml`: the paper mission on sensors in
/// the air of `paper-turbulent.toml` (moderate Dryden turbulence, a mean
/// wind, one gust). The estimator holds in turbulence: attitude RMS under
/// the calm-air bound (2.5°) in every mode flown, 3.5° in the take-off's
/// first 10 m, for seeds 1-3 whatever the outcome. In light turbulence the
/// whole mission completes on estimates for seeds 1-3, touching down under
/// 1.5 m/s. (In moderate turbulence the fixed-wing loops on the ground
/// velocity's α dived: `the_fixed_wing_flies_the_air_relative_alpha_on_sensors`
/// and docs/sensors.md, "Flying on sensors in turbulence".)
#[test]
fn paper_mission_on_sensors_in_turbulence() {
    use vskye_core::atmosphere::TurbulenceLevel;
    let src = common::mission_text("paper-sensors-turbulent.toml");
    let shipped = common::mission_str(&src);
    assert!(shipped.sensors.enabled);
    assert_eq!(shipped.wind.turbulence, Some(TurbulenceLevel::Moderate));
    assert_eq!(shipped.wind.gusts.len(), 1);
    let variant = |seed: u64, level: &str| {
        common::mission_str(&edit(
            &src,
            &[
                ("seed = 1\n", &format!("seed = {seed}\n")),
                (
                    "turbulence = \"moderate\"",
                    &format!("turbulence = \"{level}\""),
                ),
            ],
        ))
    };
    let runs: Vec<(u64, &str, Report)> = std::thread::scope(|sc| {
        let hs: Vec<_> = [(1, "moderate"), (2, "moderate"), (3, "moderate")]
            .into_iter()
            .chain([(1, "light"), (2, "light"), (3, "light")])
            .map(|(seed, level)| {
                let m = variant(seed, level);
                sc.spawn(move || (seed, level, report_of(m)))
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (seed, level, r) in &runs {
        let est = r.estimation.as_ref().expect("flown on sensors");
        for e in est.iter().filter(|e| e.steps > 50) {
            // The take-off climbs through the first 10 m, where the
            // standard's turbulence is at its shortest scale (L_w = h) and
            // the tilt reference sees the most unmodelled acceleration:
            // seed 3 in moderate air measures 2.51°.
            let bound = if e.mode == Mode::Takeoff { 3.5 } else { 2.5 };
            assert!(
                e.attitude_deg.rms < bound && e.attitude_deg.rms > 0.1,
                "{level} seed {seed} {:?}: attitude RMS {:.2}°",
                e.mode,
                e.attitude_deg.rms
            );
        }
        if *level == "light" {
            assert_eq!(
                r.outcome,
                Outcome::Completed,
                "light seed {seed}: {:?}",
                r.crash
            );
            assert_eq!(
                r.transitions.len(),
                2,
                "light seed {seed}: transition and back"
            );
            let touchdown = r.touchdowns.first().expect("a touchdown");
            assert!(
                *touchdown < 1.5,
                "light seed {seed}: touchdown {touchdown} m/s"
            );
        }
    }
}

/// The angle of attack the fixed-wing loops fly on (the stall guard's air
/// path), on sensors: the synthetic α of `estimator::flow` (normal specific
/// force and pitot against the airframe model) against the true α, in the
/// fixed-wing mode, in calm air (`paper-sensors.toml`) and in moderate
/// turbulence (`paper-sensors-turbulent.toml`), and against the flow angle
/// of the ground velocity it replaced (`synthetic_alpha = false`). With
/// the ground α, a downdraft lowered the stall guard's pitch cap into a
/// dive: moderate seeds 1, 2 and 4 crashed from the circuit; with the
/// synthetic α none of seeds 1-5 crashes and every one flies its circuit
/// to the back-transition (which may still time out: docs/sensors.md,
/// "Flying on sensors in turbulence").
#[test]
fn the_fixed_wing_flies_the_air_relative_alpha_on_sensors() {
    let turbulent = common::mission_text("paper-sensors-turbulent.toml");
    let moderate = |seed: u64, synthetic: bool| {
        let mut m = common::mission_str(&edit(
            &turbulent,
            &[("seed = 1\n", &format!("seed = {seed}\n"))],
        ));
        m.estimator.flow.synthetic_alpha = synthetic;
        m
    };
    let calm = |synthetic: bool| {
        let mut m = paper_sensors(1, "aided");
        m.estimator.flow.synthetic_alpha = synthetic;
        m
    };
    let runs: Vec<(String, u64, bool, Report)> = std::thread::scope(|sc| {
        let mut hs = vec![
            sc.spawn(move || ("calm".to_string(), 1, true, report_of(calm(true)))),
            sc.spawn(move || ("calm".to_string(), 1, false, report_of(calm(false)))),
        ];
        for (seed, synthetic) in (1..=5)
            .map(|s| (s, true))
            .chain([1, 2, 4].map(|s| (s, false)))
        {
            hs.push(sc.spawn(move || {
                let r = report_of(moderate(seed, synthetic));
                ("moderate".to_string(), seed, synthetic, r)
            }));
        }
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (air, seed, synthetic, r) in &runs {
        let what = format!("{air} seed {seed}, synthetic α {synthetic}");
        let fw = r
            .estimation
            .as_ref()
            .and_then(|e| e.iter().find(|e| e.mode == Mode::FixedWing))
            .expect("a fixed-wing phase on sensors");
        let a = fw.alpha_deg.expect("a valid pitot in fixed wing");
        println!("{what}: {:?}, fixed-wing α error {a:?}°", r.outcome);
        match (air.as_str(), *synthetic) {
            ("calm", true) => assert!(a.rms < 0.1 && a.max < 0.5, "{what}: {a:?}"),
            // The ground α is the air α less the estimated-velocity error.
            ("calm", false) => assert!(a.rms > 0.15, "{what}: {a:?}"),
            (_, true) => {
                assert!(a.rms < 0.7 && a.max < 3.0, "{what}: {a:?}");
                assert_ne!(r.outcome, Outcome::Crashed, "{what}: {:?}", r.crash);
                assert_eq!(r.transitions.len(), 2, "{what}: the circuit is flown");
            }
            (_, false) => {
                assert!(a.rms > 3.0, "{what}: {a:?}");
                assert_eq!(r.outcome, Outcome::Crashed, "{what}");
            }
        }
    }
}

/// With the wind laws on (`[controller.wind] enabled`: the aero-force
/// observer, the lean for the wind, the weathervane and the wind-aware
/// back-transition), the paper mission on sensors completes in moderate
/// turbulence, where the paper's loops alone time out after the circuit
/// (seeds 1, 2 and 5; docs/sensors.md, "Flying on sensors in turbulence"): every
/// transition under 3 m of height lost, the first touch-down under
/// 1.25 m/s, within the 20 minutes the mission plans for.
#[test]
fn with_the_wind_laws_the_paper_mission_on_sensors_completes_in_moderate_turbulence() {
    let src = common::mission_text("paper-sensors-turbulent.toml");
    let runs: Vec<(u64, Report)> = std::thread::scope(|sc| {
        let hs: Vec<_> = [1, 2, 5]
            .into_iter()
            .map(|seed| {
                let m = common::mission_str(&edit(
                    &src,
                    &[
                        ("seed = 1\n", &format!("seed = {seed}\n")),
                        (
                            "[controller.wind]\nenabled = false",
                            "[controller.wind]\nenabled = true",
                        ),
                    ],
                ));
                assert!(m.wind_control.enabled, "the wind laws are on");
                sc.spawn(move || (seed, report_of(m)))
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (seed, r) in &runs {
        assert_eq!(
            r.outcome,
            Outcome::Completed,
            "seed {seed}: {}",
            r.summary()
        );
        assert!(r.sim_time_s < 1200.0, "seed {seed}: {} s", r.sim_time_s);
        assert_eq!(r.transitions.len(), 2, "seed {seed}");
        for t in &r.transitions {
            assert!(t.altitude_loss_m < 3.0, "seed {seed}: {t:?}");
        }
        let touchdown = r.touchdowns.first().expect("a touchdown");
        assert!(*touchdown < 1.25, "seed {seed}: touchdown {touchdown} m/s");
    }
}
