//! The command line as a user runs it: headless runs, CSV, report, errors.

mod common;

use common::cli::{bin, ok, run_ok, stderr, with_csv};
use common::csv::Csv;
use common::mission_path;

#[test]
fn step_schedule_writes_csv_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, json) = (dir.path().join("f.csv"), dir.path().join("f.json"));
    let mut cmd = bin();
    cmd.arg(mission_path("vtol-steps.toml"))
        .arg("--fast")
        .arg("--report")
        .arg(&json);
    let (stdout, Csv { header, rows }) = with_csv(cmd, &csv);
    assert!(
        stdout.contains("completed") && stdout.contains("ISE") && stdout.contains("settling"),
        "{stdout}"
    );

    let required = "t,x,y,z,u,v,w,q0,q1,q2,q3,p,q,r,roll,pitch,yaw,airspeed,alpha,delta_r,delta_l,lambda_r,lambda_l,x_ref,y_ref,z_ref,mode";
    for col in required.split(',') {
        assert!(header.iter().any(|h| h == col), "missing column {col}");
    }
    // 97 s at 50 Hz, both ends included; time is step/50 exactly.
    assert_eq!(rows.len(), 4851);
    let ti = header.iter().position(|h| h == "t").unwrap();
    for (k, r) in rows.iter().enumerate() {
        let t: f64 = r[ti].parse().unwrap();
        assert_eq!(t, k as f64 / 50.0, "row {k}");
        assert!(r[ti].len() <= 6, "time printed as {}", r[ti]);
    }
    let mi = header.iter().position(|h| h == "mode").unwrap();
    assert!(rows.iter().all(|r| r[mi] == "vtol"));
    // The quaternion is a unit quaternion in every row.
    let q: Vec<usize> = ["q0", "q1", "q2", "q3"]
        .iter()
        .map(|c| header.iter().position(|h| h == c).unwrap())
        .collect();
    for r in &rows {
        let n: f64 = q
            .iter()
            .map(|&i| r[i].parse::<f64>().unwrap().powi(2))
            .sum();
        assert!((n - 1.0).abs() < 1e-12);
    }

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["outcome"], "completed");
    assert_eq!(report["sim_time_s"], 97.0);
    assert!(report["wall_time_s"].as_f64().unwrap() > 0.0);
    let phase = &report["phases"][0];
    for k in ["name", "kind", "start_s", "end_s"] {
        assert!(!phase[k].is_null(), "phase.{k}");
    }
    let vars = phase["variables"].as_array().unwrap();
    let x = vars.iter().find(|v| v["name"] == "x").unwrap();
    for k in ["ise", "settling_time_s", "max_abs_error", "overshoot"] {
        assert!(x[k].is_number(), "x.{k} = {}", x[k]);
    }
}

#[test]
fn same_mission_same_output() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str| {
        let p = dir.path().join(name);
        run_ok(
            bin()
                .arg(mission_path("takeoff.toml"))
                .args(["--quiet", "--duration", "30", "--csv"])
                .arg(&p),
        );
        std::fs::read(p).unwrap()
    };
    assert_eq!(run("a.csv"), run("b.csv"));
}

/// `--seed` replaces the mission's seed: the same seed flies the same
/// flight byte for byte, the mission's own seed given on the command line
/// flies the mission as it is, and another seed other sensor noise.
#[test]
fn seed_flag_chooses_the_flight() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, seed: Option<&str>| {
        let (csv, report) = (
            dir.path().join(name),
            dir.path().join(format!("{name}.json")),
        );
        let mut cmd = bin();
        cmd.arg(mission_path("paper-sensors.toml"))
            .args(["--quiet", "--duration", "8", "--csv"])
            .arg(&csv)
            .arg("--report")
            .arg(&report);
        if let Some(s) = seed {
            cmd.args(["--seed", s]);
        }
        run_ok(&mut cmd);
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
        (std::fs::read(csv).unwrap(), report["seed"].as_u64())
    };
    let (own, own_seed) = run("own.csv", None);
    let (one, one_seed) = run("one.csv", Some("1"));
    let (seven, seven_seed) = run("seven.csv", Some("7"));
    let (seven_again, _) = run("seven-again.csv", Some("7"));
    assert_eq!(
        (own_seed, one_seed, seven_seed),
        (Some(1), Some(1), Some(7))
    );
    assert_eq!(own, one, "--seed 1 is the mission's own seed");
    assert_eq!(seven, seven_again, "same seed, same flight");
    assert_ne!(seven, one, "another seed, other sensor noise");
    let bad = bin()
        .arg(mission_path("paper-sensors.toml"))
        .args(["--quiet", "--seed=-3", "--report", "/dev/null"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(stderr(&bad).contains("--seed"), "{}", stderr(&bad));
}

/// The estimate's CSV columns: on sensors they hold the estimate (close to
/// the truth, not equal to it) once the estimator has aligned, the
/// fixed-wing legs' `alpha_est` is the synthetic α; with sensors off they
/// are empty.
#[test]
fn csv_estimate_columns_follow_the_truth_on_sensors_and_are_empty_without() {
    let dir = tempfile::tempdir().unwrap();
    let est = [
        "q0_est",
        "x_est",
        "y_est",
        "z_est",
        "airspeed_est",
        "alpha_est",
        "vz_est",
    ];
    let mut cmd = bin();
    cmd.arg(mission_path("paper-sensors.toml"))
        .args(["--quiet", "--duration", "260"]);
    let (_, csv) = with_csv(cmd, &dir.path().join("s.csv"));
    let mode = csv.col("mode");
    let num = csv.numeric();
    let c = |n: &str| csv.col(n);
    let aligned: Vec<&Vec<f64>> = num.iter().filter(|r| !r[c("q0_est")].is_nan()).collect();
    assert!(
        aligned.len() > num.len() * 9 / 10,
        "{} of {}",
        aligned.len(),
        num.len()
    );
    for r in &aligned {
        let dp = ((r[c("x_est")] - r[c("x")]).powi(2)
            + (r[c("y_est")] - r[c("y")]).powi(2)
            + (r[c("z_est")] - r[c("z")]).powi(2))
        .sqrt();
        assert!(
            dp < 10.0,
            "position estimate {dp} m off at t = {}",
            r[c("t")]
        );
    }
    // (airspeed estimate, airspeed, α estimate, α) of the fixed-wing rows.
    let fw: Vec<[f64; 4]> = csv
        .rows
        .iter()
        .zip(&num)
        .filter(|(row, _)| row[mode] == "fixed_wing")
        .map(|(_, r)| {
            [
                r[c("airspeed_est")],
                r[c("airspeed")],
                r[c("alpha_est")],
                r[c("alpha")],
            ]
        })
        .collect();
    assert!(fw.len() > 1000, "{} fixed-wing rows", fw.len());
    let rms = |est: usize, truth: usize| {
        (fw.iter().map(|r| (r[est] - r[truth]).powi(2)).sum::<f64>() / fw.len() as f64).sqrt()
    };
    let airspeed = rms(0, 1);
    let alpha_deg = rms(2, 3).to_degrees();
    assert!(
        airspeed < 0.3 && airspeed > 0.0,
        "airspeed RMS {airspeed} m/s"
    );
    assert!(alpha_deg < 0.5 && alpha_deg > 0.0, "alpha RMS {alpha_deg}°");

    let mut cmd = bin();
    cmd.arg(mission_path("takeoff.toml"))
        .args(["--quiet", "--duration", "5"]);
    let (_, off) = with_csv(cmd, &dir.path().join("off.csv"));
    for n in est {
        let i = off.col(n);
        assert!(off.rows.iter().all(|r| r[i].is_empty()), "{n} not empty");
    }
}

#[test]
fn open_loop_run_follows_the_table_with_no_controller() {
    use vskye_core::dynamics::Plant;
    let m = common::mission_file("open-loop.toml");
    let samples = common::flight::fly(m.clone()).samples;
    assert_eq!(samples.len(), 201);
    assert!(samples
        .iter()
        .all(|s| s.mode == vskye_core::telemetry::Mode::OpenLoop));
    // Bit-for-bit the plant driven directly by the table.
    let ic = &m.initial;
    let mut plant = Plant::new(m.airframe.clone(), ic.state, ic.on_ground, ic.actuators);
    for (k, s) in samples.iter().enumerate() {
        assert_eq!(s.state, plant.state, "step {k}");
        let t = k as f64 / 50.0;
        let e = m.open_loop.iter().rev().find(|e| e.t <= t + 1e-9).unwrap();
        assert_eq!((s.cmd.delta_r, s.cmd.lambda_r), (e.delta_r, e.lambda_r));
        let cmd = s.cmd;
        for _ in 0..20 {
            plant.step(&cmd, 1e-3);
        }
    }
    // The tilt pulse pitched it (θ_v > 0 from +λ), the differential pulse yawed ψ_v.
    assert!(samples[100].vertical.theta_v.abs() > 1e-3);
    assert!(samples[200].vertical.psi_v.abs() > 1e-3);
}

#[test]
fn bad_input_gives_a_located_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, "name = \"x\"\n[initial]\nkind = \"hover\"\nposition_ned = [0.0, 0.0, -10.0]\n[[phases]]\nkind = \"vtol\"\nwaypoints = [{ position_ned = [0.0, 0.0, -5.0], acceptance_radius_m = -1.0 }]\n").unwrap();
    let out = bin()
        .arg(&p)
        .args(["--csv"])
        .arg(dir.path().join("o.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("bad.toml:7:")
            && err.contains("acceptance_radius_m")
            && err.contains("must be > 0"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
    let out = bin()
        .arg(dir.path().join("missing.toml"))
        .args(["--csv", "x.csv"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("missing.toml"));
}

/// The benchmark prints its figures (their values are machine-dependent and
/// recorded in BENCHMARKS.md, not asserted here).
#[test]
fn bench_prints_speed_and_kernel_figures() {
    let stdout = run_ok(bin().args(["bench", "--repeat", "1"]));
    assert!(stdout.contains("simulated 97.00 s"), "{stdout}");
    let speed: f64 = stdout
        .split("speed: ")
        .nth(1)
        .and_then(|s| s.split('×').next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no speed figure in {stdout}"));
    assert!(speed > 0.0);
    for condition in ["drifting sideways", "climbing", "cruise", "at rest"] {
        assert!(stdout.contains(condition), "{condition} missing: {stdout}");
    }
}

/// A reader that goes away (`vskye-viz bench | head -1`) ends the output,
/// not the program with a panic.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    let mut child = bin()
        .args(["bench", "--repeat", "1"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert!(!stderr(&out).contains("panicked"), "{}", stderr(&out));
    ok(&out);
}

/// `tune --margins`: a header and one row per loop, each with its design
/// point's margins and their worst over the box (never better).
#[test]
fn tune_prints_every_loops_margins() {
    let out = ok(&bin().args(["tune", "--margins"]).output().unwrap());
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with("vtol.") || l.starts_with("fixed_wing."))
        .collect();
    assert_eq!(rows.len(), 12, "{out}");
    for r in rows {
        // GM+, GM− ("-": none), PM, ωc, DM at the design point; GM+, GM−, PM, DM over the box.
        let x: Vec<f64> = r
            .split('|')
            .skip(1)
            .flat_map(|part| part.split_whitespace())
            .map(|w| w.parse().unwrap_or(f64::NAN))
            .collect();
        assert_eq!(x.len(), 9, "{r}");
        assert!(x[2] > 30.0 && x[7] <= x[2] && x[8] <= x[4], "{r}");
    }
}
