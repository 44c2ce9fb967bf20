//! Flying a campaign's runs: one run is exactly a single flight (load,
//! step to the end, report) plus reading its metrics; the runs are spread
//! over a rayon pool and come back in run order, so the table does not
//! depend on the number of jobs.

use super::edit::KeyPath;
use super::spec::{load_table, Campaign};
use super::{Error, ShardError};
use super::{NoProgress, Progress};
use crate::mission::Mission;
use crate::sim::{Report, SimError, Simulation, StepOutput};
use crate::telemetry::EventKind;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Metrics every campaign table has (empty where the mission has none).
pub const FIXED_METRICS: &[&str] = &[
    "transition.altitude_lost_m",
    "transition.duration_s",
    "transition.peak_load_factor",
    "touchdown.speed_m_s",
    "touchdown.miss_m",
];

/// Outcome of a run whose drawn values the mission loader rejected.
pub const INVALID: &str = "invalid";
/// Outcome of a run whose mission loads but cannot be flown (e.g. the gain
/// design fails for its airframe: `Simulation::new` refuses it).
pub const NOT_FLYABLE: &str = "not_flyable";

/// The columns of a campaign's table after `run`, `seed`: the varied
/// keys, then `outcome`, `sim_time_s` and the metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    /// The varied keys (dotted mission paths), in campaign order.
    pub keys: Vec<String>,
    /// The metric names: the fixed ones, then `ise.<phase>.<variable>`.
    pub metrics: Vec<String>,
}

impl Columns {
    /// The varied keys of `c`, the fixed metrics, and `ise.<phase>.<variable>`
    /// for every variable the nominal flight (`[set]`, each distribution's
    /// typical value, the first grid point) tracks: every shard and every
    /// run of a campaign has the same columns.
    pub fn probe(c: &Campaign) -> Result<Columns, Error> {
        let mut t = c.base.clone();
        for w in &c.varied {
            let v = match &w.source {
                super::spec::Source::Grid(v) => v[0].clone(),
                super::spec::Source::Vary(d) => d.representative(),
            };
            w.key.set(&mut t, v).map_err(|e| Error::Nominal(e.into()))?;
        }
        let m = load_table(&t, &c.mission_file()).map_err(Error::Nominal)?;
        let flight = fly(m, |_| {}).map_err(|e| Error::Nominal(e.into()))?;
        let mut metrics: Vec<String> = FIXED_METRICS.iter().map(|s| s.to_string()).collect();
        for (i, p) in flight.report.phases.iter().enumerate() {
            for v in &p.variables {
                metrics.push(format!("ise.{i}.{}", v.name));
            }
        }
        Ok(Columns {
            keys: c.varied.iter().map(|w| w.key.text.clone()).collect(),
            metrics,
        })
    }
}

/// A flight's report and what the runner measured besides.
pub struct Flight {
    /// The simulation's end-of-flight report.
    pub report: Report,
    /// Horizontal distance (m) from the last touchdown to the position
    /// reference the aircraft was landing on.
    pub touchdown_miss_m: Option<f64>,
}

/// Flies `mission` to its end, as a single headless flight does; `observe`
/// sees every step (the sinks of `sweep --run`).
pub fn fly(mission: Mission, mut observe: impl FnMut(&StepOutput)) -> Result<Flight, SimError> {
    let t0 = Instant::now();
    let mut sim = Simulation::new(mission)?;
    let mut miss = None;
    while !sim.finished() {
        let out = sim.step();
        if out
            .events
            .iter()
            .any(|e| matches!(e.kind, EventKind::Touchdown { .. }))
        {
            let (p, r) = (sim.plant.state.p_ned, out.sample.refs.p_ned);
            miss = Some((p.x - r.x).hypot(p.y - r.y));
        }
        observe(&out);
    }
    Ok(Flight {
        report: sim.report(t0.elapsed().as_secs_f64()),
        touchdown_miss_m: miss,
    })
}

/// One row of `runs.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// Run index within the campaign (0-based).
    pub run: u64,
    /// The run's mission seed (`run_seed`).
    pub seed: u64,
    /// The drawn values, in `Columns::keys` order.
    pub values: Vec<toml::Value>,
    /// The flight's outcome name (e.g. `completed`), or `invalid` / `not_flyable`.
    pub outcome: String,
    /// Flight time flown (s); `None` when not flown.
    pub sim_time_s: Option<f64>,
    /// In `Columns::metrics` order.
    pub metrics: Vec<Option<f64>>,
    /// Why the run was not flown (outcome `invalid` or `not_flyable`).
    pub error: Option<String>,
}

impl RunRow {
    /// The flight completed its mission (counts as a success).
    pub fn completed(&self) -> bool {
        self.outcome == "completed"
    }
}

/// The metrics of a flight in `cols` order.
pub fn metrics(cols: &Columns, f: &Flight) -> Vec<Option<f64>> {
    let r = &f.report;
    let tr = r
        .transitions
        .iter()
        .find(|t| t.strategy != "back_transition");
    cols.metrics
        .iter()
        .map(|m| match m.as_str() {
            "transition.altitude_lost_m" => tr.map(|t| t.altitude_loss_m),
            "transition.duration_s" => tr.and_then(|t| t.duration_s),
            "transition.peak_load_factor" => tr.map(|t| t.peak_load_factor),
            "touchdown.speed_m_s" => r.touchdowns.last().copied(),
            "touchdown.miss_m" => f.touchdown_miss_m,
            ise => {
                let mut it = ise.splitn(3, '.').skip(1);
                let (i, name) = (it.next()?.parse::<usize>().ok()?, it.next()?);
                r.phases
                    .get(i)?
                    .variables
                    .iter()
                    .find(|v| v.name == name)
                    .map(|v| v.ise)
            }
        })
        .collect()
}

/// Flies run `run` of `c` (with `extra` edits applied first).
pub fn fly_run(
    c: &Campaign,
    cols: &Columns,
    run: u64,
    extra: &[(KeyPath, toml::Value)],
    observe: impl FnMut(&StepOutput),
) -> (RunRow, Option<Flight>) {
    let seed = c.run_seed(run);
    let invalid = |values: Vec<toml::Value>, outcome: &str, e: String| RunRow {
        run,
        seed,
        values,
        outcome: outcome.into(),
        sim_time_s: None,
        metrics: vec![None; cols.metrics.len()],
        error: Some(e),
    };
    let (table, values) = match c.mission_table(run, extra) {
        Ok(x) => x,
        Err(e) => return (invalid(c.values(run), INVALID, e.to_string()), None),
    };
    let mission = match load_table(&table, &c.mission_file()) {
        Ok(m) => m,
        Err(e) => return (invalid(values, INVALID, e.to_string()), None),
    };
    match fly(mission, observe) {
        Ok(f) => {
            let row = RunRow {
                run,
                seed,
                values,
                outcome: f.report.outcome.name().into(),
                sim_time_s: Some(f.report.sim_time_s),
                metrics: metrics(cols, &f),
                error: None,
            };
            (row, Some(f))
        }
        Err(e) => (invalid(values, NOT_FLYABLE, e.to_string()), None),
    }
}

/// Runs `run % n == k - 1` of `total` (shard `k` of `n`).
pub fn shard_runs(total: u64, shard: Option<(u64, u64)>) -> Vec<u64> {
    match shard {
        None => (0..total).collect(),
        Some((k, n)) => (0..total).filter(|i| i % n == k - 1).collect(),
    }
}

/// Parses `K/N` (1 ≤ K ≤ N).
pub fn parse_shard(s: &str) -> Result<(u64, u64), ShardError> {
    let bad = || ShardError(s.to_string());
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n) = (
        k.trim().parse::<u64>().map_err(|_| bad())?,
        n.trim().parse::<u64>().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The number of worker threads: `jobs`, or every core for 0.
pub fn job_count(jobs: usize) -> usize {
    if jobs > 0 {
        jobs
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

/// Flies `runs` on `jobs` threads (0: all cores), silently (no progress
/// bar), and returns their rows in the order of `runs`.
pub fn fly_all(
    c: &Campaign,
    cols: &Columns,
    runs: &[u64],
    extra: &[(KeyPath, toml::Value)],
    jobs: usize,
) -> Result<Vec<RunRow>, Error> {
    let rows = fly_many(c, cols, runs, extra, jobs, &NoProgress, None)?;
    Ok(rows.into_iter().map(|(r, _)| r).collect())
}

/// A run's trajectory, decimated (m, NED), for a campaign recording.
pub type Track = Vec<[f32; 3]>;

/// `fly_all`, telling `progress` of each run flown, and keeping each run's position every `track_every` control steps (and
/// the last one) when asked: only a recording needs them.
pub fn fly_many(
    c: &Campaign,
    cols: &Columns,
    runs: &[u64],
    extra: &[(KeyPath, toml::Value)],
    jobs: usize,
    progress: &dyn Progress,
    track_every: Option<u64>,
) -> Result<Vec<(RunRow, Track)>, Error> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(job_count(jobs))
        .thread_name(|i| format!("campaign-{i}"))
        .build()?;
    progress.start(runs.len() as u64, "runs");
    let (done, ok) = (AtomicU64::new(0), AtomicU64::new(0));
    let rows = pool.install(|| {
        runs.par_iter()
            .map(|&i| {
                let mut track = Track::new();
                let mut last = None;
                let (row, _) = fly_run(c, cols, i, extra, |out| {
                    if let Some(every) = track_every {
                        let p = out.sample.state.p_ned;
                        let p = [p.x as f32, p.y as f32, p.z as f32];
                        if out.sample.step % every == 0 {
                            track.push(p);
                            last = None;
                        } else {
                            last = Some(p);
                        }
                    }
                });
                track.extend(last);
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                let k = ok.fetch_add(row.completed() as u64, Ordering::Relaxed)
                    + row.completed() as u64;
                progress.step(&format!("success {:.1} %", 100.0 * k as f64 / d as f64));
                (row, track)
            })
            .collect::<Vec<_>>()
    });
    progress.finish();
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_runs() {
        assert_eq!(parse_shard("2/8"), Ok((2, 8)));
        for bad in ["0/3", "4/3", "1/0", "x", "1/2/3", "-1/2"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
        let mut all: Vec<u64> = (1..=3).flat_map(|k| shard_runs(10, Some((k, 3)))).collect();
        assert_eq!(shard_runs(10, Some((2, 3))), vec![1, 4, 7]);
        all.sort();
        assert_eq!(all, shard_runs(10, None));
        assert!(shard_runs(2, Some((3, 3))).is_empty());
    }
}
