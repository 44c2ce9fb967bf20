//! Campaigns: determinism across job counts, shards merged = whole, `--run I`
//! = row I, the draws' distributions, summary statistics and the Wilson
//! interval on known data, the optimiser, located errors in campaign files.

mod common;

use common::cli::{bin, ok, BIN};
use common::text::{hover_at, step_to};
use std::path::Path;
use std::process::Command;
use vskye_core::campaign::optimize::{self, Study};
use vskye_core::campaign::{
    fly_run, quantile, sweep, wilson, Campaign, Columns, KeyPath, NoProgress, RunsTable, Summary,
};

/// A short flight with a touchdown: take off to 5 m, 3 m north, land (≈ 16 s).
const HOP: &str = r#"
name = "hop"
duration = 40.0
[initial]
kind = "ground"
[[phases]]
kind = "takeoff"
altitude_m = 5.0
[[phases]]
kind = "vtol"
speed_m_s = 2.0
waypoints = [ { position_ned = [3.0, 0.0, -5.0], acceptance_radius_m = 0.5, hold_s = 1.0 } ]
[[phases]]
kind = "land"
"#;

/// Writes `hop.toml` and `c.toml` (the campaign) into `dir`.
fn setup(dir: &Path, campaign: &str) -> std::path::PathBuf {
    std::fs::write(dir.join("hop.toml"), HOP).unwrap();
    let p = dir.join("c.toml");
    std::fs::write(&p, campaign).unwrap();
    p
}

/// Mass, wind and a grid over the leg speed: 2 × 6 = 12 runs.
const DISPERSED: &str = r#"
mission = "hop.toml"
runs = 6
seed = 11
[set]
"wind.velocity_ned" = [0.0, 0.0, 0.0]
[vary]
"airframe.mass_kg" = { normal = [0.748, 0.03], truncate = [0.70, 0.80] }
"wind.velocity_ned[1]" = { uniform = [-2.0, 2.0] }
"controller.gains" = { choice = ["tuned", "published"] }
[grid]
"phases[1].speed_m_s" = [1.0, 2.5]
"#;

#[test]
fn runs_csv_is_the_same_for_any_job_count_and_run_i_is_row_i() {
    let dir = tempfile::tempdir().unwrap();
    let c = Campaign::load(&setup(dir.path(), DISPERSED)).unwrap();
    assert_eq!(c.total_runs(), 12);
    let one = sweep(&c, 1, None, &NoProgress).unwrap();
    let two = sweep(&c, 2, None, &NoProgress).unwrap();
    let csv = one.table.to_csv();
    assert_eq!(csv, two.table.to_csv());
    assert_eq!(one.summary.to_json(), two.summary.to_json());
    // Columns: run, seed, the varied keys exactly as written (grid first),
    // outcome, sim_time_s, the metrics.
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with(
        "run,seed,phases[1].speed_m_s,airframe.mass_kg,controller.gains,wind.velocity_ned[1],outcome,sim_time_s,\
         transition.altitude_lost_m,transition.duration_s,transition.peak_load_factor,touchdown.speed_m_s,touchdown.miss_m,ise.0."
    ), "{header}");
    // The grid: runs 0-5 at 1 m/s, 6-11 at 2.5 m/s; each run its own seed.
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert!(rows[..6].iter().all(|r| r[2] == "1.0") && rows[6..].iter().all(|r| r[2] == "2.5"));
    let mut seeds: Vec<&str> = rows.iter().map(|r| r[1]).collect();
    seeds.dedup();
    assert_eq!(seeds.len(), 12);
    // A completed hop has landed: touchdown speed and miss are filled in;
    // the mission has no transition, so its columns are empty.
    let tdi = header
        .split(',')
        .position(|h| h == "touchdown.speed_m_s")
        .unwrap();
    assert!(rows.iter().all(|r| r[8].is_empty()));
    assert!(rows
        .iter()
        .filter(|r| r[6] == "completed")
        .all(|r| r[tdi].parse::<f64>().is_ok() && r[tdi + 1].parse::<f64>().unwrap() < 0.5));

    // A run flown alone gives its row exactly, in the library …
    let cols = Columns::probe(&c).unwrap();
    let (row7, _) = fly_run(&c, &cols, 7, &[], |_| {});
    assert_eq!(row7, one.rows[7]);
    // … and on the command line (`--run I` prints the header and the row).
    let cfile = dir.path().join("c.toml");
    let report = dir.path().join("r7.json");
    let trace = dir.path().join("r7.csv");
    let out = ok(&bin()
        .arg("sweep")
        .arg(&cfile)
        .args(["--run", "7", "-q", "--report"])
        .arg(&report)
        .arg("--csv")
        .arg(&trace)
        .output()
        .unwrap());
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[lines.len() - 2], header);
    assert_eq!(lines[lines.len() - 1], csv.lines().nth(8).unwrap());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(json["seed"].as_u64().unwrap().to_string(), rows[7][1]);
    assert!(std::fs::read_to_string(&trace).unwrap().lines().count() > 100);
}

#[test]
fn three_shards_merged_are_the_unsharded_sweep_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let cfile = setup(dir.path(), DISPERSED);
    let d = |n: &str| dir.path().join(n);
    ok(&bin()
        .arg("sweep")
        .arg(&cfile)
        .arg("--out")
        .arg(d("whole"))
        .args(["--jobs", "2", "-q"])
        .output()
        .unwrap());
    // The shards as a batch engine's tasks 0, 1, 2 run them, through the
    // script the Kubernetes and Slurm manifests call.
    let script = common::repo().join("deploy/run-shard.sh");
    for index in 0..3u64 {
        ok(&Command::new("sh")
            .arg(&script)
            .arg(index.to_string())
            .arg("3")
            .arg(&cfile)
            .arg(dir.path())
            .args(["--jobs", "1"])
            .env("VSKYE_VIZ", BIN)
            .output()
            .unwrap());
        // Task k holds the runs with run % 3 == k.
        let t = RunsTable::parse(
            &std::fs::read_to_string(d(&format!("shard-{index}/runs.csv"))).unwrap(),
        )
        .unwrap();
        assert!(t.run_indices().unwrap().iter().all(|i| i % 3 == index));
        assert_eq!(t.rows.len(), 4);
    }
    // A task index past the count is refused.
    let bad = Command::new("sh")
        .arg(&script)
        .args(["3", "3"])
        .arg(&cfile)
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let merged = ok(&bin()
        .args(["sweep", "merge"])
        .args([d("shard-2"), d("shard-0"), d("shard-1")])
        .arg("--out")
        .arg(d("merged"))
        .output()
        .unwrap());
    assert!(merged.contains("12 runs"), "{merged}");
    for f in ["runs.csv", "summary.json"] {
        assert_eq!(
            std::fs::read(d("whole").join(f)).unwrap(),
            std::fs::read(d("merged").join(f)).unwrap(),
            "{f}"
        );
    }
    // A missing shard is an error, not a smaller table.
    let out = bin()
        .args(["sweep", "merge"])
        .args([d("shard-0"), d("shard-2")])
        .arg("--out")
        .arg(d("bad"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("run 1 is missing"));
}

/// The Slurm array asks for one CPU per task (a larger default pends
/// forever on a smaller node without an error from sbatch), maps an array
/// that does not start at 0 onto shard indices from 0, and refuses to run
/// anywhere but from the project root, where it finds run-shard.sh.
#[test]
fn the_slurm_script_fits_any_node_and_runs_from_the_project_root() {
    let script = common::repo().join("deploy/slurm-sweep.sh");
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(text.contains("\n#SBATCH --cpus-per-task=1\n"), "{text}");
    let dir = tempfile::tempdir().unwrap();
    let cfile = setup(dir.path(), DISPERSED);
    let task = |submit_dir: &Path| {
        Command::new("bash")
            .arg(&script)
            .arg(&cfile)
            .arg(dir.path())
            .env("SLURM_SUBMIT_DIR", submit_dir)
            .env("SLURM_ARRAY_TASK_ID", "5")
            .env("SLURM_ARRAY_TASK_MIN", "4")
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .env_remove("SLURM_CPUS_PER_TASK")
            .env("VSKYE_VIZ", BIN)
            .output()
            .unwrap()
    };
    let elsewhere = task(dir.path());
    assert_eq!(elsewhere.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&elsewhere.stderr).contains("from the project root"));
    ok(&task(&common::repo()));
    let t =
        RunsTable::parse(&std::fs::read_to_string(dir.path().join("shard-1/runs.csv")).unwrap())
            .unwrap();
    assert!(t.run_indices().unwrap().iter().all(|i| i % 3 == 1));
    assert_eq!(t.rows.len(), 4);
}

/// Mean and standard deviation.
fn moments(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (
        m,
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
    )
}

#[test]
fn draws_follow_their_distributions() {
    // 4000 draws (nothing is flown: `values` is the draw of run i alone).
    let dir = tempfile::tempdir().unwrap();
    let c = Campaign::load(&setup(
        dir.path(),
        r#"
mission = "hop.toml"
runs = 4000
seed = 5
[set]
"wind.velocity_ned" = [0.0, 0.0, 0.0]
[vary]
"airframe.mass_kg" = { normal = [0.75, 0.02] }
"airframe.ixx" = { normal = [0.033, 0.002], truncate = [0.033, 0.05] }
"wind.velocity_ned[0]" = { uniform = [-3.0, 1.0] }
"wind.velocity_ned[1]" = { uniform = [-3.0, 1.0], truncate = [-1.0, 5.0] }
"controller.gains" = { choice = ["tuned", "published", "tuned"] }
"#,
    ))
    .unwrap();
    let n = c.total_runs() as usize;
    let draws: Vec<Vec<toml::Value>> = (0..n as u64).map(|i| c.values(i)).collect();
    // Columns in alphabetical key order.
    let keys: Vec<&str> = c.varied.iter().map(|w| w.key.text.as_str()).collect();
    assert_eq!(
        keys,
        [
            "airframe.ixx",
            "airframe.mass_kg",
            "controller.gains",
            "wind.velocity_ned[0]",
            "wind.velocity_ned[1]"
        ]
    );
    let col = |j: usize| -> Vec<f64> { draws.iter().map(|d| d[j].as_float().unwrap()).collect() };
    let sqn = (n as f64).sqrt();
    // Normal(0.75, 0.02): the mean within 4 standard errors, the sd within
    // 4 of its standard errors (sd / √(2n)).
    let (m, s) = moments(&col(1));
    assert!((m - 0.75).abs() < 4.0 * 0.02 / sqn, "mean {m}");
    assert!(
        (s - 0.02).abs() < 4.0 * 0.02 / (2.0 * n as f64).sqrt(),
        "sd {s}"
    );
    // Truncated to the upper half: a half-normal, mean μ + σ√(2/π),
    // sd σ√(1 − 2/π); every draw inside.
    let ixx = col(0);
    assert!(ixx.iter().all(|x| (0.033..=0.05).contains(x)));
    let (m, s) = moments(&ixx);
    let (hm, hs) = (
        0.033 + 0.002 * (2.0 / std::f64::consts::PI).sqrt(),
        0.002 * (1.0 - 2.0 / std::f64::consts::PI).sqrt(),
    );
    assert!(
        (m - hm).abs() < 4.0 * hs / sqn,
        "half-normal mean {m} vs {hm}"
    );
    assert!(
        (s - hs).abs() < 4.0 * hs / (2.0 * n as f64).sqrt() * 1.3,
        "half-normal sd {s} vs {hs}"
    );
    // Uniform[-3, 1]: within bounds, mean −1 and sd 4/√12.
    let u = col(3);
    assert!(u.iter().all(|x| (-3.0..1.0).contains(x)));
    let (m, s) = moments(&u);
    let sd = 4.0 / 12f64.sqrt();
    assert!((m + 1.0).abs() < 4.0 * sd / sqn, "uniform mean {m}");
    assert!((s - sd).abs() < 0.03 * sd, "uniform sd {s}");
    // Truncated to [-1, 5]: uniform on [-1, 1].
    let t = col(4);
    assert!(t.iter().all(|x| (-1.0..1.0).contains(x)));
    assert!(moments(&t).0.abs() < 4.0 * (2.0 / 12f64.sqrt()) / sqn);
    assert!(t.iter().any(|x| *x < -0.99) && t.iter().any(|x| *x > 0.99));
    // Choice: each entry equally likely ("tuned" is listed twice: 2/3).
    let tuned = draws
        .iter()
        .filter(|d| d[2].as_str() == Some("tuned"))
        .count() as f64;
    let p = 2.0 / 3.0;
    assert!(
        (tuned - p * n as f64).abs() < 4.0 * (n as f64 * p * (1.0 - p)).sqrt(),
        "{tuned}"
    );
    // Draws are independent between keys: mass and wind uncorrelated.
    let (a, b) = (col(1), col(3));
    let (ma, sa) = moments(&a);
    let (mb, sb) = moments(&b);
    let r = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - ma) * (y - mb))
        .sum::<f64>()
        / ((n - 1) as f64 * sa * sb);
    assert!(r.abs() < 4.0 / sqn, "correlation {r}");
}

#[test]
fn summary_statistics_and_the_wilson_interval_on_known_data() {
    // Wilson 95 %: 8 of 10 → [0.4902, 0.9433]; 0 of 20 → [0, z²/(n+z²)];
    // 20 of 20 → [n/(n+z²), 1] (Newcombe 1998, Table I, and by hand).
    let z2 = 1.959_963_984_540_054f64.powi(2);
    let (lo, hi) = wilson(8, 10);
    assert!(
        (lo - 0.490_16).abs() < 5e-5 && (hi - 0.943_32).abs() < 5e-5,
        "{lo} {hi}"
    );
    let (lo, hi) = wilson(0, 20);
    assert!(lo == 0.0 && (hi - z2 / (20.0 + z2)).abs() < 1e-12);
    let (lo, hi) = wilson(20, 20);
    assert!((lo - 20.0 / (20.0 + z2)).abs() < 1e-12 && (hi - 1.0).abs() < 1e-12);

    // 20 runs, metric = 1..20, 15 completed.
    let mut text = String::from("run,seed,k,outcome,sim_time_s,m\n");
    for i in 0..20 {
        let oc = if i < 15 { "completed" } else { "crashed" };
        let m = if i == 3 {
            String::new()
        } else {
            format!("{}", i + 1)
        };
        text.push_str(&format!("{i},0,1.0,{oc},10.0,{m}\n"));
    }
    let t = RunsTable::parse(&text).unwrap();
    assert_eq!(t.to_csv(), text);
    let s = Summary::of("known", &t, 20, None);
    assert_eq!((s.runs, s.completed), (20, 15));
    assert_eq!(s.success_rate, 0.75);
    assert_eq!(s.success_ci95, wilson(15, 20));
    // m: 1..20 without 4 (19 values): sum 206, mean 206/19; sorted
    // [1,2,3,5,…,20]: p5 at rank 0.9 → 1.9, p50 at rank 9 → 11,
    // p95 at rank 17.1 → 19.1, max 20.
    let m = s
        .metrics
        .iter()
        .find(|(n, _)| n == "m")
        .unwrap()
        .1
        .clone()
        .unwrap();
    assert_eq!(m.count, 19);
    assert!((m.mean - 206.0 / 19.0).abs() < 1e-12);
    assert!((m.p5 - 1.9).abs() < 1e-12 && m.p50 == 11.0 && (m.p95 - 19.1).abs() < 1e-12);
    assert_eq!(m.max, 20.0);
    assert_eq!(s.value("sim_time_s", "p95"), Some(10.0));
    assert_eq!(quantile(&[0.0, 10.0], 0.25), 2.5);
    let table = s.table();
    assert!(
        table.contains("success rate 75.0 % (95 % CI 53.1–88.8 %)"),
        "{table}"
    );
}

#[test]
fn the_optimiser_finds_the_minimum_of_a_known_objective() {
    // Hover with a position step of p metres at t = 0: the x ISE grows with
    // |p| (≈ p² while the tilt is not saturated) and is zero at p = 0.
    let dir = tempfile::tempdir().unwrap();
    let step = format!(
        "duration = 6.0\n{}{}",
        hover_at(-50.0),
        step_to(6.0, [1.5, 0.0, -50.0])
    );
    std::fs::write(dir.path().join("step.toml"), step).unwrap();
    let p = dir.path().join("study.toml");
    std::fs::write(
        &p,
        r#"
mission = "step.toml"
runs = 1
[optimize]
objective = "ise.0.x"
statistic = "mean"
constraints = ["success_rate >= 0.99"]
budget = 24
[optimize.parameters]
"phases[0].steps[0].position_ned[0]" = [-3.0, 2.0]
"#,
    )
    .unwrap();
    let c = Campaign::load(&p).unwrap();
    let study = Study::from_campaign(&c).unwrap();
    assert_eq!(
        study.parameters[0].start, 1.5,
        "starts from the mission's value"
    );
    let r = optimize::run(&c, &study, 1, &NoProgress).unwrap();
    assert!(r.history.len() <= 24);
    let (first, best) = (&r.history[0], &r.history[r.best]);
    assert_eq!(first.params, vec![1.5]);
    let x = best.params[0];
    assert!(x.abs() < 0.25, "best p = {x}");
    assert!(
        best.objective.unwrap() < 0.05 * first.objective.unwrap(),
        "{:?} → {:?}",
        first.objective,
        best.objective
    );
    assert!(best.feasible);
    // Outputs: the history, the fragment (an array element: a comment) and
    // the mission with the best value in place.
    let out = dir.path().join("out");
    optimize::write_dir(&out, &c, &study, &r).unwrap();
    let hist = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert_eq!(hist.lines().count(), r.history.len() + 1);
    assert!(
        hist.starts_with("evaluation,phases[0].steps[0].position_ned[0],objective,success_rate,")
    );
    let best_toml = std::fs::read_to_string(out.join("best.toml")).unwrap();
    assert!(best_toml.contains(&format!("# phases[0].steps[0].position_ned[0] = {x}")));
    let bm = vskye_core::mission::Mission::load(&out.join("best-mission.toml")).unwrap();
    let vskye_core::mission::Phase::Setpoints { steps, .. } = &bm.phases[0].phase else {
        panic!("a setpoints phase")
    };
    assert_eq!(steps[0].position_ned.unwrap()[0], x);
}

#[test]
fn campaign_file_errors_are_located() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str)] = &[
        (
            "mission = \"hop.toml\"\nrnus = 3\n",
            "c.toml:2:1: `rnus`: unknown key `rnus`, did you mean `runs`?",
        ),
        ("runs = 3\n", "c.toml:1:1: no `mission`"),
        (
            "mission = \"hop.toml\"\ndesign = \"sometimes\"\n",
            "c.toml:2:1: `design`: expected \"nominal\" or \"per_run\", got \"sometimes\"",
        ),
        (
            "mission = \"nope.toml\"\n",
            "c.toml:1:1: `mission`: cannot read",
        ),
        (
            "mission = \"hop.toml\"\nruns = 0\n",
            "c.toml:2:1: `runs`: expected a whole number ≥ 1, got 0",
        ),
        (
            "mission = \"hop.toml\"\n[vary]\n\"airframe.mas_kg\" = { normal = [1.0, 0.1] }\n",
            "c.toml:3:1: `vary.\"airframe.mas_kg\"`: the mission loader rejects `airframe.mas_kg` = 1.0: \
             `airframe.mas_kg`: unknown airframe parameter `mas_kg`, did you mean `mass_kg`?",
        ),
        (
            "mission = \"hop.toml\"\n[vary]\n\"phases[7].altitude_m\" = { uniform = [1.0, 2.0] }\n",
            "c.toml:3:1: `vary.\"phases[7].altitude_m\"`: `phases` has 3 element(s): there is no `phases[7]`",
        ),
        (
            "mission = \"hop.toml\"\n[vary]\n\"wind.velocity_ned[1]\" = { uniform = [1.0, 2.0] }\n",
            "c.toml:3:1: `vary.\"wind.velocity_ned[1]\"`: `wind.velocity_ned` is not in the mission",
        ),
        (
            "mission = \"hop.toml\"\n\n[grid]\n\"phases[0].altitude_m\" = [5.0, -1.0]\n",
            "c.toml:4:1: `grid.\"phases[0].altitude_m\"`: the mission loader rejects `phases[0].altitude_m` = -1.0: `phases[0].altitude_m`:",
        ),
        (
            "mission = \"hop.toml\"\n[vary]\n\"airframe.mass_kg\" = { normal = [0.7, -0.1] }\n",
            "c.toml:3:1: `vary.\"airframe.mass_kg\"`: normal: the sd must be ≥ 0, got -0.1",
        ),
        (
            "mission = \"hop.toml\"\n[vary]\nseed = { uniform = [1.0, 2.0] }\n",
            "c.toml:3:1: `vary.seed`: the mission seed is the run's own seed",
        ),
        (
            "mission = \"hop.toml\"\n[vary]\n\"phases[1].speed_m_s\" = { uniform = [1.0, 2.0], truncate = [5.0, 6.0] }\n",
            "c.toml:3:1: `vary.\"phases[1].speed_m_s\"`: truncate [5, 6] does not overlap uniform [1, 2]",
        ),
        (
            "mission = \"hop.toml\"\n[optimize]\nobjective = \"transition.altitude_lost\"\n\
             [optimize.parameters]\n\"phases[1].speed_m_s\" = [1.0, 3.0]\n",
            "c.toml:3:1: `optimize.objective`: unknown metric `transition.altitude_lost`, did you mean `transition.altitude_lost_m`?",
        ),
        (
            "mission = \"hop.toml\"\n[optimize]\nobjective = \"touchdown.miss_m\"\n\
             constraints = [\"success_rate > 0.9\"]\n[optimize.parameters]\n\"phases[1].speed_m_s\" = [1.0, 3.0]\n",
            "c.toml:4:1: `optimize.constraints`: `success_rate > 0.9`: expected `QUANTITY >= VALUE`",
        ),
        (
            "mission = \"hop.toml\"\n[optimize]\nobjective = \"touchdown.miss_m\"\n\
             [optimize.parameters]\n\"phases[1].speed_m_s\" = [-1.0, 3.0]\n",
            "c.toml:5:1: `optimize.parameters.\"phases[1].speed_m_s\"`: the mission loader rejects `phases[1].speed_m_s` = -1",
        ),
    ];
    for (src, want) in cases {
        let p = setup(dir.path(), src);
        let err = Campaign::load(&p)
            .and_then(|c| Study::from_campaign(&c).map(|_| c))
            .err()
            .unwrap_or_else(|| panic!("accepted:\n{src}"))
            .to_string();
        let err = err.replace(&format!("{}/", dir.path().display()), "");
        assert!(err.starts_with(want), "\n{src}\ngave  {err}\nwanted {want}");
    }
    // On the command line: the message and exit status 2.
    let p = setup(dir.path(), cases[5].0);
    let out = bin()
        .arg("sweep")
        .arg(&p)
        .arg("--out")
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("c.toml:3:1: `vary.\"airframe.mas_kg\"`"));
}

#[cfg(feature = "viz")]
#[test]
fn a_campaign_recording_holds_every_run_the_histograms_and_the_scatter_plots() {
    let dir = tempfile::tempdir().unwrap();
    let cfile = setup(dir.path(), DISPERSED);
    let rrd = dir.path().join("c.rrd");
    let out = dir.path().join("o");
    ok(&bin()
        .arg("sweep")
        .arg(&cfile)
        .arg("--out")
        .arg(&out)
        .arg("--save")
        .arg(&rrd)
        .arg("-q")
        .output()
        .unwrap());
    // Recording changes nothing in the table.
    let c = Campaign::load(&cfile).unwrap();
    let plain = sweep(&c, 1, None, &NoProgress).unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("runs.csv")).unwrap(),
        plain.table.to_csv()
    );
    if !common::rrd::reader_available("a_campaign_recording_holds_every_run") {
        return;
    }
    let s = common::rrd::summary(&rrd);
    assert_eq!(s["complete"], true, "{s}");
    let entities = s["entities"].as_object().unwrap();
    // One trajectory per run, under its outcome.
    for r in &plain.rows {
        let p = format!("/world/runs/{}/run\\ {}", r.outcome, r.run);
        assert!(entities.contains_key(&p), "{p} missing");
    }
    let runs = entities
        .keys()
        .filter(|k| k.starts_with("/world/runs/"))
        .count();
    assert_eq!(runs, 12);
    for p in [
        "/histograms/touchdown.speed_m_s",
        "/histograms/ise.1.x",
        "/versus/touchdown.miss_m/airframe.mass_kg",
        "/versus/touchdown.miss_m/wind.velocity_ned\\[1\\]",
    ] {
        assert!(entities.contains_key(p), "{p} missing from {entities:?}");
    }
    // No histogram of a metric no run has (the hop has no transition).
    assert!(!entities.contains_key("/histograms/transition.altitude_lost_m"));
}

#[test]
fn runs_that_cannot_be_flown_are_counted_not_hidden() {
    // Choices whose first values are fine (the campaign loads: grid values
    // and typical draws are checked before flying), with a second value the
    // loader rejects (below the stall speed: `invalid`) or for which the
    // fixed-wing design fails (`not_flyable`: no level trim within the
    // actuators with the aerodynamic centre 50 mm aft, designed per run).
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        common::repo().join("campaigns/transition-mission.toml"),
        dir.path().join("t.toml"),
    )
    .unwrap();
    let p = dir.path().join("c.toml");
    std::fs::write(
        &p,
        r#"
mission = "t.toml"
runs = 12
seed = 4
design = "per_run"
[set]
duration = 20.0
[vary]
"phases[0].airspeed_m_s" = { choice = [15.0, 5.0] }
"airframe.x_ac_m" = { choice = [0.008, 0.05] }
"#,
    )
    .unwrap();
    let c = Campaign::load(&p).unwrap();
    let s = sweep(&c, 2, None, &NoProgress).unwrap();
    // Columns: airframe.x_ac_m, phases[0].airspeed_m_s.
    let mut seen = std::collections::BTreeSet::new();
    for r in &s.rows {
        let (x_ac, v) = (
            r.values[0].as_float().unwrap(),
            r.values[1].as_float().unwrap(),
        );
        let err = r.error.as_deref().unwrap_or("");
        if v == 5.0 {
            assert_eq!(r.outcome, "invalid");
            assert!(err.contains("stall"), "{err}");
        } else if x_ac == 0.05 {
            assert_eq!(r.outcome, "not_flyable");
            assert!(err.contains("fixed-wing gains"), "{err}");
        } else {
            assert!(r.error.is_none() && r.sim_time_s.is_some(), "{r:?}");
            continue;
        }
        assert!(r.sim_time_s.is_none() && r.metrics.iter().all(Option::is_none));
        seen.insert(r.outcome.clone());
    }
    assert_eq!(seen.len(), 2, "both kinds drawn in 12 runs: {seen:?}");
    let n = |o: &str| s.rows.iter().filter(|r| r.outcome == o).count() as u64;
    assert_eq!(s.summary.outcomes.get("invalid"), Some(&n("invalid")));
    assert_eq!(
        s.summary.outcomes.get("not_flyable"),
        Some(&n("not_flyable"))
    );
    assert_eq!(s.summary.completed, n("completed"));
}

#[test]
fn airframe_dispersions_change_the_aircraft_not_the_autopilots_model() {
    // The mission's own airframe is the nominal one the autopilot is
    // designed on; each run flies a dispersed copy of it.
    let campaign = |design: &str| {
        format!(
            "mission = \"hop.toml\"\nruns = 2\nseed = 5\n{design}\n[set]\n\"airframe.izz\" = 0.03\n\
             [vary]\n\"airframe.mass_kg\" = {{ uniform = [0.80, 0.85] }}\n\
             \"airframe.x_ac_m\" = {{ uniform = [0.004, 0.012] }}\n"
        )
    };
    let dir = tempfile::tempdir().unwrap();
    let c = Campaign::load(&setup(dir.path(), &campaign(""))).unwrap();
    assert_eq!(c.design, vskye_core::campaign::Design::Nominal);
    let cols = Columns::probe(&c).unwrap();
    let (row, flight) = fly_run(&c, &cols, 1, &[], |_| {});
    let r = flight.expect("flown").report;
    assert_eq!(row.outcome, "completed", "{row:?}");
    let nominal = vskye_core::params::Airframe {
        izz: 0.03,
        ..Default::default()
    };
    assert_eq!(r.design_airframe, nominal);
    assert_eq!(Some(r.airframe.mass_kg), row.values[0].as_float());
    assert_eq!(Some(r.airframe.x_ac_m), row.values[1].as_float());
    assert!(r.airframe.mass_kg >= 0.80 && r.airframe.x_ac_m >= 0.004);
    assert_eq!((r.airframe.izz, r.airframe.cd90), (0.03, nominal.cd90));
    // The report JSON names every field of both.
    let json = serde_json::to_value(&r).unwrap();
    let fields = serde_json::to_value(&nominal).unwrap();
    for key in ["airframe", "design_airframe"] {
        let got = json[key].as_object().unwrap();
        assert_eq!(got.len(), fields.as_object().unwrap().len(), "{key}");
    }
    assert_eq!(json["design_airframe"], fields);

    // Designed per run, the autopilot knows each run's aircraft.
    let per_run = setup(dir.path(), &campaign("design = \"per_run\""));
    let c = Campaign::load(&per_run).unwrap();
    let (_, flight) = fly_run(&c, &cols, 1, &[], |_| {});
    let r = flight.expect("flown").report;
    assert_eq!(r.design_airframe, r.airframe);
    assert_eq!(Some(r.airframe.mass_kg), row.values[0].as_float());
}

/// Issue 19: runs of `campaigns/robust-cycle.toml` with the failsafes off
/// (the control failures alone): three dispersed aircraft (slow servos
/// 6-8 rad/s or motors ≥ 40 ms, 4-6 m/s of wind) whose back-transition
/// brake tumbled and crashed while its attitude loops ran at 10 rad/s
/// behind those lags; slowed to 0.4/(τ_servo + τ_motor) of the design
/// airframe they fly the whole cycle and land softly.
#[test]
fn robust_cycle_slow_actuator_back_transitions_reach_the_hover() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/robust-cycle.toml");
    let c = Campaign::load(&file).unwrap();
    let cols = Columns::probe(&c).unwrap();
    let td = cols
        .metrics
        .iter()
        .position(|m| m == "touchdown.speed_m_s")
        .expect("a touch-down speed column");
    let off = [(
        KeyPath::parse("controller.failsafe.enabled").unwrap(),
        toml::Value::Boolean(false),
    )];
    for run in [26, 82, 134] {
        let (row, _) = fly_run(&c, &cols, run, &off, |_| {});
        assert_eq!(row.outcome, "completed", "run {run}: {row:?}");
        let speed = row.metrics[td].expect("touched down");
        assert!(speed <= 1.5, "run {run}: touch-down at {speed} m/s");
    }
}
