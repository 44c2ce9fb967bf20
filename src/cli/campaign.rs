//! `vskye-viz sweep` and `vskye-viz optimize`: the arguments and what they
//! do with the library's campaigns (`vskye_core::campaign`).

use super::csv::CsvWriter;
use anyhow::{anyhow, bail, Context, Result};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use vskye_core::campaign::runner::{fly_run, job_count, Columns};
use vskye_core::campaign::spec::{load_table, Campaign};
use vskye_core::campaign::{optimize, output};

/// Fly a campaign: Monte-Carlo dispersions and grids over one mission.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// Campaign file (TOML).
    pub campaign: Option<PathBuf>,
    /// Directory for runs.csv and summary.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (0: all cores).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub jobs: usize,
    /// Fly only the runs with run % N == K-1 (a batch job's share).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Fly run I alone, identically, with the outputs of a single flight.
    #[arg(long, value_name = "I")]
    pub run: Option<u64>,
    /// With --run: write a CSV row per control step.
    #[arg(long, value_name = "FILE.csv", requires = "run")]
    pub csv: Option<PathBuf>,
    /// With --run: write the run report as JSON.
    #[arg(long, value_name = "FILE.json", requires = "run")]
    pub report: Option<PathBuf>,
    /// With --run: that flight's recording; otherwise the campaign's
    /// (trajectories coloured by outcome, metric histograms).
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<PathBuf>,
    /// Measure the sweep's speed against single flights and print figures.
    #[arg(long, conflicts_with_all = ["run", "out", "shard"])]
    pub bench: bool,
    /// Don't print the table (or the run's summary).
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(clap::Subcommand, Debug)]
pub enum SweepCommand {
    /// Merge the output directories of a sharded sweep into one.
    Merge {
        /// Shard output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Directory for the merged runs.csv and summary.json.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Don't print the table.
        #[arg(long, short)]
        quiet: bool,
    },
}

/// Optimise mission parameters over a campaign (a study file).
#[derive(clap::Args, Debug)]
pub struct OptimizeArgs {
    /// Study file (a campaign with an [optimize] table).
    pub study: PathBuf,
    /// Directory for history.csv, best.toml and best-mission.toml.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads per evaluation (0: all cores).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub jobs: usize,
    /// Record the convergence (Rerun).
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<PathBuf>,
    /// Print only the result.
    #[arg(long, short)]
    pub quiet: bool,
}

fn stdout(s: &str) {
    let _ = std::io::stdout().write_all(s.as_bytes());
}

fn load(path: &Path) -> Result<Campaign> {
    Ok(Campaign::load(path)?)
}

/// `vskye-viz sweep …`; the exit status.
pub fn sweep_main(a: SweepArgs) -> Result<i32> {
    if let Some(SweepCommand::Merge { dirs, out, quiet }) = &a.command {
        let dirs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
        let (name, table, planned) = output::merge(&dirs)?;
        let s = output::write_dir(out, &name, &table, planned, None)?;
        if !quiet {
            stdout(&s.table());
        }
        return Ok(0);
    }
    let path = a.campaign.as_deref().ok_or_else(|| {
        anyhow!("sweep: give a campaign file (or `sweep merge DIR... --out DIR`)")
    })?;
    let c = load(path)?;
    if a.bench {
        return bench(&c, a.jobs);
    }
    if let Some(i) = a.run {
        return reproduce(&c, i, &a);
    }
    let out = a
        .out
        .as_deref()
        .ok_or_else(|| anyhow!("sweep: give --out DIR for runs.csv and summary.json"))?;
    let shard = a
        .shard
        .as_deref()
        .map(vskye_core::campaign::parse_shard)
        .transpose()
        .map_err(|e| anyhow!("--shard: {e}"))?;
    #[cfg(not(feature = "viz"))]
    if a.save.is_some() {
        bail!("--save: this build has no Rerun support (the `viz` feature is off)");
    }
    #[cfg(feature = "viz")]
    let every = a
        .save
        .is_some()
        .then_some(vskye_logger::campaign::TRACK_EVERY);
    #[cfg(not(feature = "viz"))]
    let every = None;
    let (s, _tracks) = vskye_core::campaign::sweep_tracked(
        &c,
        a.jobs,
        shard,
        &super::progress::Bar::new(!a.quiet),
        every,
    )?;
    let summary = output::write_dir(out, &c.name, &s.table, c.total_runs(), shard)?;
    report_invalid(&s.rows);
    #[cfg(feature = "viz")]
    if let Some(p) = &a.save {
        vskye_logger::campaign::save_campaign(p, &c, &s, &_tracks)?;
    }
    if !a.quiet {
        stdout(&summary.table());
        stdout(&format!(
            "{} runs flown in {:.2} s wall on {} thread(s); wrote {}/runs.csv and summary.json\n",
            s.rows.len(),
            s.wall_s,
            job_count(a.jobs),
            out.display()
        ));
    }
    Ok(0)
}

/// The first few loader rejections, on stderr (the table says `invalid`).
fn report_invalid(rows: &[vskye_core::campaign::RunRow]) {
    let bad: Vec<_> = rows.iter().filter(|r| r.error.is_some()).collect();
    for r in bad.iter().take(3) {
        eprintln!(
            "warning: run {} ({}): {}",
            r.run,
            r.outcome,
            r.error.as_deref().unwrap_or("")
        );
    }
    if bad.len() > 3 {
        eprintln!(
            "warning: {} runs not flown in all (outcome `invalid` or `not_flyable`)",
            bad.len()
        );
    }
}

/// `--run I`: the run's flight with a single flight's outputs, then its
/// row of the table (header and row, as in runs.csv).
fn reproduce(c: &Campaign, i: u64, a: &SweepArgs) -> Result<i32> {
    if i >= c.total_runs() {
        bail!(
            "--run {i}: the campaign has {} runs (0..{})",
            c.total_runs(),
            c.total_runs() - 1
        );
    }
    let cols = Columns::probe(c)?;
    let mut csv = match &a.csv {
        Some(p) => Some(CsvWriter::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        ))?),
        None => None,
    };
    #[cfg(feature = "viz")]
    let mut rec = match &a.save {
        Some(p) => {
            use vskye_logger::{open, RerunConfig};
            let (t, _) = c.mission_table(i, &[]).map_err(|e| anyhow!(e))?;
            let m = load_table(&t, &c.mission_file()).map_err(|e| anyhow!(e))?;
            let cfg = RerunConfig {
                save: Some(p.clone()),
                live: Vec::new(),
                log_rate_hz: 1.0 / m.timing.control_period_s,
                quiet: a.quiet,
                notice: |line| eprintln!("{line}"),
                live_plot_window_s: None,
            };
            Some(open(&cfg, &m).map_err(super::fly::viewer_error)?.sink)
        }
        None => None,
    };
    #[cfg(not(feature = "viz"))]
    if a.save.is_some() {
        bail!("--save: this build has no Rerun support (the `viz` feature is off)");
    }
    let mut write_err = None;
    #[cfg(feature = "viz")]
    let mut rec_err: Option<vskye_core::run::SinkError> = None;
    let (row, flight) = fly_run(c, &cols, i, &[], |out| {
        if let Some(w) = &mut csv {
            if let Err(e) = w.write(&out.sample) {
                write_err.get_or_insert(e);
            }
        }
        #[cfg(feature = "viz")]
        if let Some(r) = &mut rec {
            use vskye_core::run::Sink;
            if let Err(e) = r.sample(out) {
                rec_err.get_or_insert(e);
            }
        }
    });
    if let Some(e) = write_err {
        bail!("writing the CSV: {e}");
    }
    if let (Some(w), Some(p)) = (csv, &a.csv) {
        w.finish()
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(e) = &row.error {
        bail!("run {i} ({}): {e}", row.outcome);
    }
    let flight = flight.expect("a flown run has its flight");
    #[cfg(feature = "viz")]
    if let Some(mut r) = rec {
        use vskye_core::run::Sink;
        if let Some(e) = rec_err {
            return Err(anyhow!(e).context("recording the run"));
        }
        r.finish(&flight.report, 0)
            .map_err(|e| anyhow!(e).context("finishing the recording"))?;
    }
    if let Some(p) = &a.report {
        std::fs::write(p, serde_json::to_string_pretty(&flight.report)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if !a.quiet {
        stdout(&flight.report.summary());
    }
    stdout(&output::RunsTable::new(&cols, &[row]).to_csv());
    Ok(0)
}

/// `--bench`: the campaign's missions flown one after another as single
/// flights (loaded beforehand, nothing kept: what `vskye-viz bench` times),
/// then as a sweep (loading, flying, metrics) on 1 thread and on every core
/// (at least 2, or --jobs); best of 3 each, in simulated seconds per wall
/// second. The machine's other load only ever slows a pass down.
fn bench(c: &Campaign, jobs: usize) -> Result<i32> {
    const REPEAT: usize = 3;
    let cols = Columns::probe(c)?;
    let runs: Vec<u64> = (0..c.total_runs()).collect();
    let jobs = job_count(jobs).max(2);
    let t0 = Instant::now();
    let missions: Vec<_> = runs
        .iter()
        .map(|&i| {
            let (t, _) = c.mission_table(i, &[])?;
            load_table(&t, &c.mission_file())
        })
        .collect::<Result<_, _>>()
        .map_err(|e| anyhow!(e))?;
    let load = t0.elapsed().as_secs_f64();
    let mut single = f64::INFINITY;
    let mut cpu0 = None;
    let mut sim_s = 0.0;
    for _ in 0..REPEAT {
        let (t0, c0) = (Instant::now(), process_cpu_s());
        sim_s = 0.0;
        for m in &missions {
            let mut sim = vskye_core::sim::Simulation::new(m.clone())?;
            while !sim.finished() {
                std::hint::black_box(sim.step());
            }
            sim_s += sim.report(0.0).sim_time_s;
        }
        let wall = t0.elapsed().as_secs_f64();
        if wall < single {
            single = wall;
            cpu0 = process_cpu_s().zip(c0).map(|(a, b)| a - b);
        }
    }
    let timed = |j: usize| -> Result<(f64, Option<f64>)> {
        let mut best = (f64::INFINITY, None);
        for _ in 0..REPEAT {
            let (t0, c0) = (Instant::now(), process_cpu_s());
            vskye_core::campaign::fly_all(c, &cols, &runs, &[], j)?;
            let wall = t0.elapsed().as_secs_f64();
            if wall < best.0 {
                best = (wall, process_cpu_s().zip(c0).map(|(a, b)| a - b));
            }
        }
        Ok(best)
    };
    let (w1, cpu1) = timed(1)?;
    let (wn, cpun) = timed(jobs)?;
    let n = runs.len() as f64;
    let cpu = |c: Option<f64>| c.map_or(String::new(), |c| format!(", {:.3} s CPU", c));
    stdout(&format!(
        "campaign `{}`: {} runs, {:.1} s simulated per pass, best of {REPEAT}\n\
         loading the runs' missions alone:      {:>8.2} ms per run\n\
         single flights one after another:      {:>8.0}× real time ({:.3} s wall{})\n\
         sweep, 1 thread:                       {:>8.0}× real time ({:.3} s wall{}): {:.1} % of single flights\n\
         sweep, {jobs} threads:                      {:>8.0}× real time ({:.3} s wall{}): {:.2}× 1 thread\n",
        c.name,
        runs.len(),
        sim_s,
        1e3 * load / n,
        sim_s / single,
        single,
        cpu(cpu0),
        sim_s / w1,
        w1,
        cpu(cpu1),
        100.0 * single / w1,
        sim_s / wn,
        wn,
        cpu(cpun),
        w1 / wn,
    ));
    if let (Some(a), Some(s0)) = (cpu1, cpu0) {
        stdout(&format!(
            "per CPU second: single flights {:.0}×, sweep {:.0}× real time: the sweep at {:.1} % \
             (this holds under load, when the wall clock does not)\n",
            sim_s / s0,
            sim_s / a,
            100.0 * s0 / a
        ));
    }
    if let (Some(a), Some(b)) = (cpu1, cpun) {
        stdout(&format!(
            "CPU time, {jobs} threads / 1 thread: {:.2} (1.00 = no parallel overhead: on idle cores the \
             speed-up is then the job count; the wall-clock figure above needs idle cores)\n",
            b / a
        ));
    }
    Ok(0)
}

/// CPU time of this process so far (user + system, every thread, also
/// the ended ones), from /proc (Linux; USER_HZ is 100 there).
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the `(comm)`, which may contain spaces: utime and stime
    // are the 14th and 15th fields of the line.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?;
    Some(ticks as f64 / 100.0)
}

/// `vskye-viz optimize …`; the exit status.
pub fn optimize_main(a: OptimizeArgs) -> Result<i32> {
    let c = load(&a.study)?;
    let study = optimize::Study::from_campaign(&c)?;
    #[cfg(not(feature = "viz"))]
    if a.save.is_some() {
        bail!("--save: this build has no Rerun support (the `viz` feature is off)");
    }
    let result = optimize::run(&c, &study, a.jobs, &super::progress::Bar::new(!a.quiet))?;
    optimize::write_dir(&a.out, &c, &study, &result)?;
    #[cfg(feature = "viz")]
    if let Some(p) = &a.save {
        vskye_logger::campaign::save_convergence(p, &study, &result)?;
    }
    stdout(&result.describe(&study));
    if !a.quiet {
        stdout(&format!(
            "wrote {0}/history.csv, {0}/best.toml and {0}/best-mission.toml\n",
            a.out.display()
        ));
    }
    Ok(0)
}
