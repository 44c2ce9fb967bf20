//! Campaigns: one mission flown many times — Monte-Carlo dispersions
//! (`[vary]`), parametric grids (`[grid]`), and the optimisation of mission
//! parameters over them (`optimize`).
//!
//! A campaign file names a mission, a number of runs per grid point and a
//! seed. Run `i` gets its own seed (`dist::run_seed`, SplitMix64 of the
//! campaign seed and `i`), draws its values from its own generator and
//! flies, in-process, exactly what a single headless flight does; its
//! metrics come from the report. So a run depends on nothing but the
//! campaign and its index: not on the job count, the shard or the other
//! runs, and `sweep --run I` flies it again, identically.
//!
//! `spec` reads the file, `edit` applies dotted-key edits to the mission
//! table, `dist` draws, `runner` flies on a rayon pool, `output` writes
//! `runs.csv` and `summary.json`, `optimize` runs studies, `error` says what
//! failed (typed, naming no command-line flag); the campaign recording is
//! the logger's (`vskye_logger::campaign`); the command line (`sweep`,
//! `optimize`) is the binary's (`src/cli/campaign.rs`).

mod design;
pub mod dist;
pub mod edit;
mod error;
pub mod optimize;
pub mod output;
mod quantity;
pub mod runner;
pub mod spec;
mod stats;

pub use design::Design;
pub use edit::{EditError, KeyPath};
pub use error::{Error, ShardError};
pub use output::{merge, quantile, wilson, OutputError, RunsTable, Stats, Summary};
pub use runner::{fly_all, fly_run, parse_shard, shard_runs, Columns, RunRow, Track};
pub use spec::{Campaign, CampaignError};

/// Told how a campaign or study advances, so that a front end can draw a
/// bar (the library draws nothing). Runs finish on several threads.
pub trait Progress: Sync {
    /// `total` steps (runs, evaluations: `unit`) are about to be flown.
    fn start(&self, total: u64, unit: &'static str) {
        let _ = (total, unit);
    }
    /// One more step is done; `status` is a short summary so far
    /// (e.g. "success 98.0 %"), or empty.
    fn step(&self, status: &str) {
        let _ = status;
    }
    /// Every step is done.
    fn finish(&self) {}
}

/// No progress reports.
pub struct NoProgress;

impl Progress for NoProgress {}

/// A flown campaign (or shard).
pub struct Sweep {
    /// The varied fields and metrics, in column order.
    pub columns: Columns,
    /// One row per run flown, in run order.
    pub rows: Vec<RunRow>,
    /// The rows as the `runs.csv` table.
    pub table: RunsTable,
    /// Success rate and metric statistics over the rows.
    pub summary: Summary,
    /// Wall time of the flying alone (s).
    pub wall_s: f64,
}

/// Flies the campaign's runs (those of `shard`, if given) on `jobs`
/// threads (0: all cores), telling `progress` of each.
pub fn sweep(
    c: &Campaign,
    jobs: usize,
    shard: Option<(u64, u64)>,
    progress: &dyn Progress,
) -> Result<Sweep, Error> {
    sweep_tracked(c, jobs, shard, progress, None).map(|(s, _)| s)
}

/// `sweep`, also keeping each run's trajectory every `track_every` control
/// steps (for a recording).
pub fn sweep_tracked(
    c: &Campaign,
    jobs: usize,
    shard: Option<(u64, u64)>,
    progress: &dyn Progress,
    track_every: Option<u64>,
) -> Result<(Sweep, Vec<runner::Track>), Error> {
    let columns = Columns::probe(c)?;
    let runs = shard_runs(c.total_runs(), shard);
    let t0 = std::time::Instant::now();
    let (rows, tracks): (Vec<_>, Vec<_>) =
        runner::fly_many(c, &columns, &runs, &[], jobs, progress, track_every)?
            .into_iter()
            .unzip();
    let wall_s = t0.elapsed().as_secs_f64();
    let table = RunsTable::new(&columns, &rows);
    let summary = Summary::of(&c.name, &table, c.total_runs(), shard);
    Ok((
        Sweep {
            columns,
            rows,
            table,
            summary,
            wall_s,
        },
        tracks,
    ))
}
