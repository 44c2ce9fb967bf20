//! Mission files: malformed ones give located errors, every shipped one checks.

mod common;

use common::cli::{bin, stderr, stdout};
use common::flight::fly;
use common::text::{assert_refused, hover_at};
use vskye_core::mission::Mission;

/// (what, mission text, "line:col", substrings the message must contain)
fn malformed() -> Vec<(&'static str, String, &'static str, Vec<&'static str>)> {
    let base = format!("name = \"t\"\n{}", hover_at(-100.0));
    let hold = |extra: &str| format!("{base}{extra}{}", common::text::hold(10.0, -100.0));
    let with = |phases: &str| format!("{base}{phases}");
    vec![
        ("unknown top-level key", format!("nmae = \"x\"\n{}", &hold("")[11..]), "1:1", vec!["`nmae`", "unknown key `nmae`, did you mean `name`?"]),
        ("unknown phase key", with("[[phases]]\nkind = \"takeoff\"\naltitde_m = 10.0\n"), "7:1", vec!["`phases[0].altitde_m`", "did you mean `altitude_m`?"]),
        ("unknown phase kind", with("[[phases]]\nkind = \"takeof\"\naltitude_m = 10.0\n"), "6:8", vec!["`phases[0].kind`", "unknown value `takeof`, did you mean `takeoff`?"]),
        ("wrong type", with("[[phases]]\nkind = \"takeoff\"\naltitude_m = \"high\"\n"), "7:14", vec!["`phases[0].altitude_m`", "invalid type: string \"high\", expected a number"]),
        ("NaN", with("[[phases]]\nkind = \"takeoff\"\naltitude_m = nan\n"), "7:1", vec!["`phases[0].altitude_m`", "must be a finite number, got NaN"]),
        ("inf wind", hold("[wind]\nvelocity_ned = [inf, 0.0, 0.0]\n"), "6:1", vec!["`wind.velocity_ned`", "must be a finite number, got inf"]),
        ("zero acceptance radius", with("[[phases]]\nkind = \"vtol\"\nwaypoints = [\n  { position_ned = [0.0, 0.0, -10.0], acceptance_radius_m = 0.0 },\n]\n"), "8:39", vec!["`phases[0].waypoints[0].acceptance_radius_m`", "must be > 0, got 0"]),
        ("waypoint below the ground", with("[[phases]]\nkind = \"vtol\"\nwaypoints = [\n  { position_ned = [0.0, 0.0, -10.0] },\n  { position_ned = [5.0, 0.0, 2.0] },\n]\n"), "9:5", vec!["`phases[0].waypoints[1].position_ned`", "is below the ground"]),
        ("airspeed below stall", with("[[phases]]\nkind = \"transition\"\n[[phases]]\nkind = \"fixed_wing\"\nairspeed_m_s = 4.0\nwaypoints = [{ position_ned = [500.0, 0.0, -100.0] }]\n"), "9:1", vec!["`phases[1].airspeed_m_s`", "4 m/s is below the stall speed"]),
        ("fixed wing without transition", with("[[phases]]\nkind = \"fixed_wing\"\nwaypoints = [{ position_ned = [500.0, 0.0, -100.0] }]\n"), "6:1", vec!["`phases[0].kind`", "needs a `transition` phase before it"]),
        ("empty phase list", base.clone(), "1:1", vec!["`phases`", "the mission has no [[phases]]"]),
        ("setpoint time backwards", with("[[phases]]\nkind = \"setpoints\"\nduration_s = 20.0\nsteps = [\n  { t_s = 0.0, position_ned = [0.0, 0.0, -100.0] },\n  { t_s = 10.0, position_ned = [1.0, 0.0, -100.0] },\n  { t_s = 5.0, position_ned = [2.0, 0.0, -100.0] },\n]\n"), "11:5", vec!["`phases[0].steps[2].t_s`", "must not go backwards (5 after 10)"]),
        ("not TOML", format!("{base}[[phases]\nkind = \"takeoff\"\n"), "5:10", vec!["unclosed array table"]),
        ("array of the wrong length", with("[[phases]]\nkind = \"vtol\"\nwaypoints = [{ position_ned = [1.0, 2.0] }]\n"), "7:31", vec!["`phases[0].waypoints[0].position_ned`", "invalid length 2, expected an array of length 3"]),
        ("missing required key", with("[[phases]]\nkind = \"vtol\"\nwaypoints = [{ acceptance_radius_m = 1.0 }]\n"), "7:14", vec!["`phases[0].waypoints[0]`", "missing field `position_ned`"]),
        ("take-off without altitude", with("[[phases]]\nkind = \"takeoff\"\nclimb_rate_m_s = 1.0\n"), "6:1", vec!["`phases[0].kind`", "needs `altitude_m`"]),
        ("unknown airframe parameter", hold("[airframe]\nmass = 0.8\n"), "6:1", vec!["`airframe.mass`", "did you mean `mass_kg`?"]),
        ("negative airframe mass", hold("[airframe]\nmass_kg = -0.8\n"), "6:1", vec!["`airframe.mass_kg`", "must be a finite number > 0, got -0.8"]),
        ("per-rotor parameter of the wrong length", hold("[airframe]\nthrust_scale = [1.0]\n"), "6:1", vec!["`airframe.thrust_scale`", "must have 2 elements, got 1"]),
        ("zero rotor thrust factor", hold("[airframe]\nthrust_scale = [1.0, 0.0]\n"), "6:22", vec!["`airframe.thrust_scale[1]`", "must be a finite number > 0, got 0"]),
        ("tilt offset not a number", hold("[airframe]\ntilt_offset_deg = [0.5, \"x\"]\n"), "6:25", vec!["`airframe.tilt_offset_deg[1]`", "must be a number, got a string"]),
        ("unknown VTOL loop", hold("[controller.vtol.thetav]\nkc = 0.1\n"), "5:18", vec!["`controller.vtol.thetav`", "did you mean `theta_v`?"]),
        ("unknown gain", hold("[controller.vtol.theta_v]\nkp = 0.1\n"), "6:1", vec!["`controller.vtol.theta_v.kp`", "unknown gain `kp`", "`kc`"]),
        ("gain limits crossed", hold("[controller.vtol.theta_v]\nmin = 1.0\nmax = -1.0\n"), "5:18", vec!["`controller.vtol.theta_v`", "min (1) must not exceed max (-1)"]),
        ("unknown gain set", hold("[controller]\ngains = \"fast\"\n"), "6:9", vec!["`controller.gains`", "unknown value `fast`", "`tuned`, `published`"]),
        ("fixed-wing setpoint in VTOL", with("[[phases]]\nkind = \"setpoints\"\nduration_s = 10.0\nsteps = [{ t_s = 0.0, airspeed_m_s = 15.0 }]\n"), "8:23", vec!["`phases[0].steps[0].airspeed_m_s`", "is a fixed-wing setpoint"]),
        ("step that sets nothing", with("[[phases]]\nkind = \"setpoints\"\nduration_s = 10.0\nsteps = [{ t_s = 0.0 }]\n"), "8:10", vec!["`phases[0].steps[0]`", "sets nothing"]),
        ("negative hold", with("[[phases]]\nkind = \"vtol\"\nwaypoints = [{ position_ned = [0.0, 0.0, -10.0], hold_s = -1.0 }]\n"), "7:50", vec!["`phases[0].waypoints[0].hold_s`", "must be ≥ 0, got -1"]),
        ("input time backwards", hold("[[inputs]]\nt = 2.0\ncommand = \"turn\"\ndelta_deg = 10.0\n[[inputs]]\nt = 1.0\ncommand = \"land\"\n"), "10:1", vec!["`inputs[1].t`", "must not go backwards (1 after 2)"]),
        ("input between control steps", hold("[[inputs]]\nt = 1.234\ncommand = \"land\"\n"), "6:1", vec!["`inputs[0].t`", "must fall on a control step"]),
        ("input field of another command", hold("[[inputs]]\nt = 1.0\ncommand = \"turn\"\nnorth_m = 1.0\n"), "8:1", vec!["`inputs[0].north_m`", "is not used by a `turn` command (it takes `delta_deg`)"]),
        ("ground start above the ground", "[initial]\nkind = \"ground\"\nposition_ned = [0.0, 0.0, -5.0]\n[[phases]]\nkind = \"takeoff\"\naltitude_m = 10.0\n".to_string(), "3:1", vec!["`initial.position_ned`", "kind = \"ground\" needs z = 0"]),
        ("control period not a multiple", hold("[timing]\nphysics_dt_s = 0.003\n"), "5:2", vec!["`timing.control_period_s`", "must be a whole multiple of physics_dt_s"]),
        ("open loop with phases", format!("duration = 1.0\n{}", hold("[[actuators]]\nt = 0.0\ndelta_r = 0.0\ndelta_l = 0.0\nlambda_r = 0.0\nlambda_l = 0.0\n")), "6:3", vec!["`actuators`", "cannot also have [[phases]]"]),
        ("open-loop throttle out of range", "duration = 1.0\n[initial]\nposition_ned = [0.0, 0.0, -100.0]\n[[actuators]]\nt = 0.0\ndelta_r = 1.5\ndelta_l = 0.0\nlambda_r = 0.0\nlambda_l = 0.0\n".to_string(), "6:1", vec!["`actuators[0].delta_r`", "within [-1, 1], got 1.5"]),
        ("landing in fixed-wing flight", with("[[phases]]\nkind = \"transition\"\n[[phases]]\nkind = \"land\"\n"), "8:1", vec!["`phases[1].kind`", "cannot follow fixed-wing flight without a `back_transition`"]),
        ("back-transition in hover", with("[[phases]]\nkind = \"back_transition\"\n"), "6:1", vec!["`phases[0].kind`", "needs fixed-wing flight before it"]),
        ("unknown transition parameter", hold("[controller.transition]\npitch_rate = 90.0\n"), "6:1", vec!["`controller.transition.pitch_rate`", "did you mean `pitch_rate_deg_s`?"]),
        ("transition parameter out of range", hold("[controller.transition]\naccelerate_throttle = 1.5\n"), "6:1", vec!["`controller.transition.accelerate_throttle`", "must be in (0, 1], got 1.5"]),
        ("unknown back-transition parameter", hold("[controller.back_transition]\nmax_tilt = 20.0\n"), "6:1", vec!["`controller.back_transition.max_tilt`", "unknown back-transition parameter", "did you mean `max_tilt_deg`?"]),
        ("back-transition parameter out of range", hold("[controller.back_transition]\nmax_pull_throttle = 1.5\n"), "6:1", vec!["`controller.back_transition.max_pull_throttle`", "must be ≤ 1, got 1.5"]),
        ("back-transition parameter of the wrong type", hold("[controller.back_transition]\nhold_s = \"long\"\n"), "6:1", vec!["`controller.back_transition.hold_s`", "invalid type: string \"long\", expected"]),
        ("transition from level flight", "[initial]\nkind = \"level\"\nposition_ned = [0.0, 0.0, -200.0]\n[[phases]]\nkind = \"transition\"\n".to_string(), "5:1", vec!["`phases[0].kind`", "needs VTOL flight before it"]),
        ("transition reverse pitch out of range", with("[[phases]]\nkind = \"transition\"\nreverse_at_pitch_deg = 30.0\n"), "7:1", vec!["`phases[0].reverse_at_pitch_deg`", "must be within -80..10 deg, got 30"]),
    ]
}

#[test]
fn malformed_missions_give_located_reasons() {
    let cases = malformed();
    assert!(cases.len() >= 20);
    for (what, src, loc, needles) in cases {
        assert_refused(what, &src, loc, &needles);
    }
}

#[test]
fn check_reports_bad_files_without_flying_or_panicking() {
    let dir = tempfile::tempdir().unwrap();
    // Not UTF-8: the byte 0xff on line 2.
    let latin1 = dir.path().join("latin1.toml");
    std::fs::write(&latin1, b"name = \"x\"\ndescription = \"caf\xff\"\n").unwrap();
    let e = Mission::load(&latin1).unwrap_err().to_string();
    assert!(e.contains("latin1.toml:2:") && e.contains("UTF-8"), "{e}");
    for (what, src, loc, needles) in malformed().into_iter().take(12) {
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, &src).unwrap();
        let out = bin().arg("check").arg(&p).output().unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains(&format!("bad.toml:{loc}: ")) && err.contains(needles.last().unwrap()),
            "{what}: {err}"
        );
        assert!(!err.contains("panicked"), "{what}: {err}");
        assert!(out.stdout.is_empty(), "{what}: printed a plan");
    }
    let out = bin().arg("check").arg(&latin1).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("latin1.toml:2:"));
    // A bad file is never flown: no CSV appears.
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, &malformed()[6].1).unwrap();
    let csv = dir.path().join("never.csv");
    let out = bin().arg(&p).arg("--csv").arg(&csv).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!csv.exists());
}

fn mission_files() -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(common::repo().join("missions"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_shipped_mission_checks_and_the_flyable_ones_fly() {
    use vskye_core::sim::Simulation;
    let files = mission_files();
    for name in [
        "paper",
        "vtol-steps",
        "takeoff",
        "hover",
        "fixed-wing-circuit",
        "vtol-steps-windy",
        "open-loop",
        "vtol-box",
        "level-cruise",
    ] {
        assert!(
            files.iter().any(|f| f.file_stem().unwrap() == name),
            "missions/{name}.toml is missing"
        );
    }
    let mut flown = 0;
    for f in &files {
        let out = bin().arg("check").arg(f).output().unwrap();
        let stdout = stdout(&out);
        assert!(out.status.success(), "{}: {}", f.display(), stderr(&out));
        assert!(
            stdout.contains(": ok") && stdout.contains("phases:") && stdout.contains("total: ≈"),
            "{stdout}"
        );
        let mut m = Mission::load(f).unwrap();
        let cap = m.duration_s.map_or(5.0, |d| d.min(5.0));
        m.duration_s = Some(cap);
        // Fixed-wing and transition flight are not wired into the
        // simulation yet: those missions are checked only.
        let Ok(mut sim) = Simulation::new(m) else {
            continue;
        };
        let samples = sim.run_collect();
        let r = sim.report(0.0);
        assert!(r.crash.is_none(), "{}: {:?}", f.display(), r.crash);
        assert_eq!(samples.last().unwrap().t, cap, "{}", f.display());
        flown += 1;
    }
    assert!(flown >= 6, "only {flown} missions flew");
}

#[test]
fn the_vtol_box_flies_to_the_end_and_lands_softly() {
    use vskye_core::sim::Outcome;
    let common::flight::Flight { samples, report: r } = common::flight::fly_file("vtol-box.toml");
    assert_eq!(r.outcome, Outcome::Completed, "{}", r.summary());
    assert!(r.waypoints.iter().all(|w| w.reached_s.is_some()));
    let last = samples.last().unwrap();
    assert!(
        last.on_ground && last.state.p_ned.norm() < 0.2,
        "{:?}",
        last.state.p_ned
    );
    assert!(r.touchdowns.iter().all(|&v| v < 1.0), "{:?}", r.touchdowns);
}

#[test]
fn the_windy_schedule_holds_every_step_against_the_wind() {
    use vskye_core::sim::Outcome;
    let m = common::mission_file("vtol-steps-windy.toml");
    assert!(m.wind_ned.norm() > 1.9);
    let f = fly(m);
    assert_eq!(f.report.outcome, Outcome::Completed);
    let samples = f.samples;
    let end = samples.last().unwrap();
    let target = nalgebra::Vector3::new(0.0, 0.0, -215.0);
    let off = (end.state.p_ned - target).norm();
    eprintln!("offset at the end in wind: {off:.3} m");
    assert!(off < 0.5, "{off} m off the last step");
}

#[test]
fn the_plan_lists_phases_legs_and_a_rough_duration() {
    use vskye_core::plan::Plan;
    let m = common::mission_file("paper.toml");
    let plan = Plan::of(&m);
    let kinds: Vec<_> = plan.phases.iter().map(|p| p.kind).collect();
    assert_eq!(kinds, ["takeoff", "vtol", "transition", "fixed_wing"]);
    let vtol = &plan.phases[1];
    assert_eq!(vtol.legs.len(), 5);
    assert_eq!(
        vtol.legs.last().unwrap().to_ned,
        nalgebra::Vector3::new(50.0, 50.0, -200.0)
    );
    // Straight up 190 m, then 50 m east and 50 m north.
    assert!(
        (vtol.distance_m - 290.0).abs() < 1e-9,
        "{}",
        vtol.distance_m
    );
    let fw = &plan.phases[3];
    assert_eq!(fw.legs.len(), 4);
    assert!(
        fw.distance_m > 3000.0 && fw.distance_m < 6000.0,
        "circuit of {} m",
        fw.distance_m
    );
    // Each fixed-wing leg at 15 m/s.
    for l in &fw.legs {
        assert!((l.duration_s - l.distance_m / 15.0).abs() < 1e-9);
    }
    assert!(
        plan.duration_s > 300.0 && plan.duration_s < 600.0,
        "{}",
        plan.duration_s
    );
    let text = vskye_core::plan::describe(&m);
    for needle in [
        "mission `paper`",
        "takeoff",
        "waypoint 4 [50, 50, -200]",
        "hold 5 s",
        "toward [200, 50, -200]",
        "1.00 km",
        "total: ≈",
    ] {
        assert!(text.contains(needle), "`{needle}` missing from:\n{text}");
    }
    let out = bin()
        .arg("check")
        .arg(common::mission_path("paper.toml"))
        .output()
        .unwrap();
    let stdout = stdout(&out);
    assert!(
        stdout.contains("cannot fly it yet") || !stdout.contains("note:"),
        "{stdout}"
    );
}

/// The built-in default: the paper's flight to the end of its circuit bit
/// for bit (the shipped `paper.toml`, kept by tests/golden), then the
/// back-transition, the descent and one soft touch-down on the spot.
#[test]
fn the_complete_paper_mission_is_the_paper_flight_then_lands() {
    use vskye_core::sim::Outcome;
    let paper = common::flight::fly_file("paper.toml");
    let complete = common::flight::fly_file("paper-complete.toml");
    let r = &complete.report;
    assert_eq!(r.outcome, Outcome::Completed, "{}", r.summary());
    let n = paper.samples.len() - 1;
    assert_eq!(
        common::flight::trajectory_bits(&paper.samples[..n]),
        common::flight::trajectory_bits(&complete.samples[..n]),
        "the circuit flies as in paper.toml"
    );
    assert_eq!(r.transitions.len(), 2, "transition and back-transition");
    let back = &r.transitions[1];
    assert_eq!(back.strategy, "back_transition");
    assert!(back.duration_s.is_some_and(|d| d < 10.0), "{back:?}");
    assert!(back.altitude_loss_m < 2.0, "{back:?}");
    assert!(r.waypoints.iter().all(|w| w.reached_s.is_some()));
    assert_eq!(r.touchdowns.len(), 1, "{:?}", r.touchdowns);
    assert!(r.touchdowns[0] < 1.0, "{:?}", r.touchdowns);
    let last = complete.samples.last().unwrap();
    let spot = nalgebra::Vector3::new(150.0, 50.0, 0.0);
    assert!(
        last.on_ground && (last.state.p_ned - spot).norm() < 0.5,
        "landed at {:?}",
        last.state.p_ned
    );
}

/// The documented realistic actuators (`assets/airframe-realistic.toml`:
/// servo lag 30 ms and 8 rad/s, motor lag 40 ms), loaded as `--airframe`
/// loads it: the complete paper mission still flies its whole cycle and
/// touches down softly.
#[test]
fn the_complete_paper_mission_flies_on_realistic_actuators() {
    use vskye_core::mission::LoadOptions;
    use vskye_core::sim::Outcome;
    let text =
        std::fs::read_to_string(common::repo().join("assets/airframe-realistic.toml")).unwrap();
    let base: toml::Table = text.parse().unwrap();
    let opts = LoadOptions {
        airframe_base: Some(&base),
        gains: None,
    };
    let m = Mission::load_with(&common::mission_path("paper-complete.toml"), &opts)
        .unwrap_or_else(|e| panic!("{e}"));
    let af = &m.airframe;
    assert_eq!(
        (af.servo_tau_s, af.servo_rate_rad_s, af.motor_tau_s),
        (0.03, 8.0, 0.04)
    );
    assert!(!af.ideal_actuators());
    let r = common::flight::report_of(m);
    assert_eq!(r.outcome, Outcome::Completed, "{}", r.summary());
    assert!(r.waypoints.iter().all(|w| w.reached_s.is_some()));
    assert_eq!(r.touchdowns.len(), 1, "{:?}", r.touchdowns);
    assert!(r.touchdowns[0] <= 1.5, "{:?}", r.touchdowns);
}

/// The build imperfections are airframe parameters like the others: a
/// mission sets them (integers allowed), and a campaign's dotted-key edit
/// varies one rotor's element once the array is in the mission (or in the
/// campaign's `[set]`); without it the edit is refused, as it cannot guess
/// the other element.
#[test]
fn build_imperfections_load_and_vary_per_rotor() {
    use vskye_core::campaign::KeyPath;
    let src = format!(
        "name = \"t\"\n{}[airframe]\nthrust_scale = [1, 1]\ntilt_offset_deg = [0.5, -0.25]\ncg_y_m = 0.004\n{}",
        hover_at(-100.0),
        common::text::hold(1.0, -100.0)
    );
    let m = common::mission_str(&src);
    assert_eq!(m.airframe.thrust_scale, [1.0, 1.0]);
    assert_eq!(m.airframe.tilt_offset_deg, [0.5, -0.25]);
    assert_eq!(m.airframe.cg_y_m, 0.004);
    let mut table: toml::Table = src.parse().unwrap();
    for (key, v) in [
        ("airframe.thrust_scale[0]", 1.04),
        ("airframe.tilt_offset_deg[1]", 0.9),
    ] {
        KeyPath::parse(key)
            .unwrap()
            .set(&mut table, toml::Value::Float(v))
            .unwrap();
    }
    let m = common::mission_str(&toml::to_string(&table).unwrap());
    assert_eq!(m.airframe.thrust_scale, [1.04, 1.0]);
    assert_eq!(m.airframe.tilt_offset_deg, [0.5, 0.9]);
    let mut bare: toml::Table = format!("{}{}", hover_at(-100.0), common::text::hold(1.0, -100.0))
        .parse()
        .unwrap();
    let e = KeyPath::parse("airframe.thrust_scale[0]")
        .unwrap()
        .set(&mut bare, toml::Value::Float(1.04))
        .unwrap_err()
        .to_string();
    assert!(e.contains("[set]"), "{e}");
}

/// Pinned gains are pinned: the complete tuned table (`vskye-viz tune`,
/// `assets/controller-tuned.toml`, designed on the nominal airframe)
/// pasted into a mission flies as given, without the design running on
/// the mission's airframe, here one whose aerodynamic centre is 16 mm
/// behind the CG (where the design falls back to a faster pitch placement).
#[test]
fn pinned_gains_skip_the_design_on_an_aft_centre_airframe() {
    use vskye_core::mission::{GainSet, Gains};
    use vskye_core::params::Airframe;
    use vskye_core::sim::Outcome;
    let paper = std::fs::read_to_string(common::mission_path("paper-complete.toml")).unwrap();
    let controller = "[controller]\ngains = \"tuned\"                     # or \"published\" (limit-cycles in θ_v)\n";
    let tuned =
        std::fs::read_to_string(common::repo().join("assets/controller-tuned.toml")).unwrap();
    let aft = "[airframe]\nx_ac_m = 0.016\n";
    let unpinned = common::text::edit(&paper, &[(controller, &format!("{aft}{controller}"))]);
    // Without the table the design runs on this airframe (placing its
    // pitch loop faster than the spec's, which has no ISA PID here) and
    // gives other gains than the pinned ones.
    let nominal = Gains::named(&Airframe::default(), GainSet::Tuned).unwrap();
    let designed = common::mission_str(&unpinned).gains.fixed_wing.unwrap();
    assert_ne!(Some(&designed), nominal.fixed_wing.as_ref().ok());

    let pinned = common::text::edit(&paper, &[(controller, &format!("{aft}{tuned}"))]);
    let m = common::mission_str(&pinned);
    assert_eq!(m.airframe.x_ac_m, 0.016);
    assert_eq!(m.gains.vtol, nominal.vtol);
    assert_eq!(
        m.gains.fixed_wing.as_ref().ok(),
        nominal.fixed_wing.as_ref().ok()
    );
    let r = common::flight::report_of(m);
    assert_eq!(r.outcome, Outcome::Completed, "{}", r.summary());
    assert_eq!(r.touchdowns.len(), 1, "{:?}", r.touchdowns);
    assert!(r.touchdowns[0] <= 1.5, "{:?}", r.touchdowns);
}

/// `[controller.design_airframe]` is the autopilot's model, laid over the
/// aircraft's `[airframe]`: its gains follow the model, the plant flies
/// the aircraft, and its keys are checked like `[airframe]`'s.
#[test]
fn the_design_airframe_is_laid_over_the_aircraft_and_designs_the_gains() {
    use vskye_core::mission::{GainSet, Gains};
    let body = format!("{}{}", hover_at(-100.0), common::text::hold(1.0, -100.0));
    let plain = common::mission_str(&format!("name = \"t\"\n[airframe]\nmass_kg = 0.8\n{body}"));
    assert_eq!(plain.design_airframe, plain.airframe);
    let src = format!(
        "name = \"t\"\n[airframe]\nmass_kg = 0.8\nizz = 0.03\n\
         [controller.design_airframe]\nmass_kg = 0.7\n{body}"
    );
    let m = common::mission_str(&src);
    assert_eq!((m.airframe.mass_kg, m.design_airframe.mass_kg), (0.8, 0.7));
    assert_eq!((m.airframe.izz, m.design_airframe.izz), (0.03, 0.03));
    let on_model = Gains::named(&m.design_airframe, GainSet::Tuned).unwrap();
    assert_eq!(m.gains.vtol, on_model.vtol);
    assert_ne!(
        m.gains.vtol,
        Gains::named(&m.airframe, GainSet::Tuned).unwrap().vtol
    );

    let bad = src.replace("mass_kg = 0.7", "mas_kg = 0.7");
    let e = Mission::from_toml(&bad, "t.toml", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`controller.design_airframe.mas_kg`: unknown airframe parameter"),
        "{e}"
    );
    let bad = src.replace("mass_kg = 0.7", "mass_kg = -0.7");
    let e = Mission::from_toml(&bad, "t.toml", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("controller.design_airframe.mass_kg"), "{e}");
}
