//! The `vskye-viz` command line. See README.md.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use vskye_viz::csvlog::CsvWriter;
use vskye_viz::mission::{GainSet, LoadOptions, Mission};
use vskye_viz::run::{run, EventPrinter, Pacing, RunOptions, Sink};
use vskye_viz::sim::{Report, Simulation, StepOutput};

/// `println!` that does not panic when stdout is gone (`vskye-viz bench |
/// head`): what is printed is a courtesy, the files written are the data.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `print!` that does not panic when stdout is gone.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

/// Flies the V-Skye tilt-rotor tail-sitter in simulation and streams the
/// flight to the Rerun viewer, live or to an .rrd file.
#[derive(Parser, Debug)]
#[command(name = "vskye-viz", version, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    fly: FlyArgs,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Validate a mission without flying and print its plan.
    Check { mission: PathBuf },
    /// Print the hover and level-flight trim points and linear models.
    Trim {
        /// Level-flight airspeed (m/s).
        #[arg(long, default_value_t = 15.0)]
        airspeed: f64,
        #[arg(long)]
        airframe: Option<PathBuf>,
    },
    /// Rerun the gain design and print the tuned gains as TOML.
    Tune {
        #[arg(long)]
        airframe: Option<PathBuf>,
    },
    /// Measure simulation speed (simulated seconds per wall second).
    Bench {
        /// Mission to fly (default: the step schedule).
        mission: Option<PathBuf>,
        /// Repetitions; the best is reported (the machine's other load only
        /// ever slows a run down).
        #[arg(long, default_value_t = 10)]
        repeat: u32,
    },
    /// Fly a campaign (dispersions, grids) in parallel; `sweep merge` joins shards.
    Sweep(vskye_viz::campaign::cli::SweepArgs),
    /// Optimise mission parameters over a campaign.
    Optimize(vskye_viz::campaign::cli::OptimizeArgs),
}

#[derive(Args, Debug)]
struct FlyArgs {
    /// Mission file (TOML); default: the built-in mission.
    mission: Option<PathBuf>,
    /// Run as fast as possible (default when no live viewer is attached).
    #[arg(long)]
    fast: bool,
    /// Run at this many times wall-clock speed.
    #[arg(long, conflicts_with = "fast")]
    speed: Option<f64>,
    /// Cap the flight at this many simulated seconds.
    #[arg(long)]
    duration: Option<f64>,
    /// Write a CSV row per control step.
    #[arg(long, value_name = "FILE.csv")]
    csv: Option<PathBuf>,
    /// Write the run report as JSON.
    #[arg(long, value_name = "FILE.json")]
    report: Option<PathBuf>,
    /// Airframe parameters (TOML), applied under the mission's [airframe].
    #[arg(long, value_name = "FILE.toml")]
    airframe: Option<PathBuf>,
    /// Gain set: `tuned` or `published` (overrides the mission).
    #[arg(long)]
    gains: Option<String>,
    /// Don't print events and the summary.
    #[arg(long, short)]
    quiet: bool,
    /// Fly live from the keyboard, in real time unless --speed; `?` shows the keys.
    #[arg(long, conflicts_with = "fast")]
    keys: bool,
    /// With --keys: write the session as a mission that replays it exactly.
    #[arg(long, value_name = "FILE.toml", requires = "keys")]
    record_script: Option<PathBuf>,
    /// Save the flight as a Rerun recording (open it with `rerun FILE.rrd`).
    #[arg(long, value_name = "FILE.rrd", help_heading = "Rerun viewer")]
    save: Option<PathBuf>,
    /// Start a local Rerun viewer and stream the flight to it (real time unless --speed/--fast).
    #[arg(long, help_heading = "Rerun viewer")]
    spawn: bool,
    /// Stream to a running Rerun viewer [default: rerun+http://127.0.0.1:9876/proxy].
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = DEFAULT_CONNECT_URL, help_heading = "Rerun viewer")]
    connect: Option<String>,
    /// Serve the web viewer and the data (view a headless machine from a browser); keeps
    /// serving after the flight until Ctrl-C.
    #[arg(long, help_heading = "Rerun viewer")]
    serve: bool,
    /// Address --serve listens on (0.0.0.0 for other machines).
    #[arg(
        long,
        value_name = "IP",
        default_value = "127.0.0.1",
        help_heading = "Rerun viewer"
    )]
    bind: String,
    /// gRPC port of the viewer for --spawn and --serve.
    #[arg(
        long,
        value_name = "PORT",
        default_value_t = 9876,
        help_heading = "Rerun viewer"
    )]
    grpc_port: u16,
    /// HTTP port of the web viewer for --serve.
    #[arg(
        long,
        value_name = "PORT",
        default_value_t = 9090,
        help_heading = "Rerun viewer"
    )]
    web_port: u16,
    /// Samples per simulated second in the recording [default: every control step, 50 Hz].
    #[arg(long, value_name = "HZ", help_heading = "Rerun viewer")]
    log_rate: Option<f64>,
    /// Testing hook: fail on purpose (`panic@SECONDS` in the sink thread, `error@SECONDS`).
    #[arg(long, hide = true, value_name = "KIND@SECONDS")]
    fault: Option<String>,
}

const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

impl FlyArgs {
    /// `--connect missions/x.toml`: the default URL, and that mission.
    fn connect_fixed(mut self) -> Self {
        if let Some(v) = &self.connect {
            if self.mission.is_none() && !v.contains("://") {
                self.mission = Some(PathBuf::from(v));
                self.connect = Some(DEFAULT_CONNECT_URL.into());
            }
        }
        self
    }
}

/// `bench`: what turbulence costs, per control step and on the flight.
fn print_turbulence_cost(m: &Mission, repeat: u32) -> Result<()> {
    let ns = vskye_viz::atmosphere::wind_ned_ns_per_call(100_000, repeat);
    outln!("atmosphere (moderate turbulence, shear, 2 gusts): {ns:.1} ns per wind_ned call, once per control step");
    // Thread CPU time, like the sensing figures: a busy shared machine
    // then slows both flights alike.
    let c = vskye_viz::bench::turbulence_cost(m, repeat, |m| {
        let (spent, sim_s) = bench_flight_with(m, 1, false, true).map_err(|e| e.to_string())?;
        Ok(sim_s / spent)
    })
    .map_err(|e| anyhow::anyhow!(e))?;
    outln!(
        "turbulence on (W20 {:.1} m/s) vs off, back to back, thread CPU time, best of {repeat}: {:.0}× vs {:.0}× real time, {:+.1} % speed",
        c.w20_m_s,
        c.turbulent_x,
        c.calm_x,
        -100.0 * c.cost()
    );
    Ok(())
}

/// The paper's complete flight, flown when no mission is given.
const DEFAULT_MISSION: &str = include_str!("../missions/paper.toml");
const DEFAULT_MISSION_NAME: &str = "built-in:missions/paper.toml";
/// What `bench` flies by default: the authors' step schedule.
const BENCH_MISSION: &str = include_str!("../missions/vtol-steps.toml");

/// CPU time of the calling thread (s), from `/proc/thread-self/schedstat`
/// (Linux; `None` elsewhere).
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Flies `m` headless `repeat` times: (best wall s, simulated s). With
/// `observe_only` the sensors and estimator run beside a flight on the
/// true state.
fn bench_flight(m: &Mission, repeat: u32) -> Result<(f64, f64)> {
    bench_flight_with(m, repeat, false, false)
}

/// As `bench_flight`; with `cpu` the time is the thread's CPU time where
/// the platform gives it (Linux), so that waiting for a core on a shared
/// machine does not count.
fn bench_flight_with(
    m: &Mission,
    repeat: u32,
    observe_only: bool,
    cpu: bool,
) -> Result<(f64, f64)> {
    let mut best = f64::INFINITY;
    let mut sim_s = 0.0;
    for _ in 0..repeat.max(1) {
        let mut sim = Simulation::new(m.clone()).map_err(|e| anyhow::anyhow!(e))?;
        if observe_only {
            sim.sensors_observe_only();
        }
        let t0 = std::time::Instant::now();
        let c0 = thread_cpu_s();
        while !sim.finished() {
            std::hint::black_box(sim.step());
        }
        let wall = t0.elapsed().as_secs_f64();
        let spent = match (c0, thread_cpu_s()) {
            (Some(a), Some(b)) if cpu && b > a => b - a,
            _ => wall,
        };
        best = best.min(spent);
        sim_s = sim.report(0.0).sim_time_s;
    }
    Ok((best, sim_s))
}

fn read_table(path: &Path) -> Result<toml::Table> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    text.parse::<toml::Table>().map_err(|e| {
        let loc = e
            .span()
            .map(|s| vskye_viz::mission::line_col(&text, s.start));
        match loc {
            Some((l, c)) => anyhow::anyhow!("{}:{l}:{c}: {}", path.display(), e.message().trim()),
            None => anyhow::anyhow!("{}: {}", path.display(), e.message().trim()),
        }
    })
}

fn load_mission(
    path: Option<&Path>,
    airframe: Option<&Path>,
    gains: Option<&str>,
) -> Result<Mission> {
    let base = airframe.map(read_table).transpose()?;
    let gains = match gains {
        None => None,
        Some("tuned") => Some(GainSet::Tuned),
        Some("published") => Some(GainSet::Published),
        Some(other) => {
            bail!("--gains: unknown gain set `{other}` (expected `tuned` or `published`)")
        }
    };
    let opts = LoadOptions {
        airframe_base: base.as_ref(),
        gains,
    };
    let m = match path {
        Some(p) => Mission::load_with(p, &opts)?,
        None => Mission::from_toml_with(DEFAULT_MISSION, DEFAULT_MISSION_NAME, &opts)?,
    };
    Ok(m)
}

struct CsvSink {
    w: Option<CsvWriter<std::io::BufWriter<std::fs::File>>>,
    path: PathBuf,
}

impl Sink for CsvSink {
    fn name(&self) -> &str {
        "csv"
    }
    fn sample(&mut self, out: &StepOutput) -> Result<()> {
        if let Some(w) = &mut self.w {
            w.write(&out.sample)
                .with_context(|| format!("writing {}", self.path.display()))?;
        }
        Ok(())
    }
    fn finish(&mut self, _: &Report, _: u64) -> Result<()> {
        if let Some(w) = self.w.take() {
            w.finish()
                .with_context(|| format!("writing {}", self.path.display()))?;
        }
        Ok(())
    }
}

fn fly(args: FlyArgs) -> Result<i32> {
    let args = args.connect_fixed();
    let mut mission = load_mission(
        args.mission.as_deref(),
        args.airframe.as_deref(),
        args.gains.as_deref(),
    )?;
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be a positive number of seconds, got {d}");
        }
        mission.duration_s = Some(mission.duration_s.map_or(d, |m| m.min(d)));
    }
    if let Some(x) = args.speed {
        if !(x.is_finite() && x > 0.0) {
            bail!("--speed must be a positive factor, got {x}");
        }
    }
    // Outputs: --csv/--report are headless; --save/--spawn/--connect/--serve go through Rerun.
    let headless_outputs = args.csv.is_some() || args.report.is_some();
    let mut spawn = args.spawn;
    if !headless_outputs
        && args.save.is_none()
        && !args.spawn
        && args.connect.is_none()
        && !args.serve
    {
        if cfg!(feature = "viz") && rerun_on_path() {
            eprintln!(
                "no output given: starting the Rerun viewer (as --spawn). Other outputs: --save FILE.rrd, \
                 --connect [URL], --serve, --csv FILE.csv, --report FILE.json"
            );
            spawn = true;
        } else {
            bail!(
                "no output given, and no Rerun viewer (`rerun`) on PATH to show the flight in. Choose outputs:\n  \
                 --save FILE.rrd   save a Rerun recording\n  \
                 --spawn           start a Rerun viewer (install it: pip install rerun-sdk==0.36.3)\n  \
                 --connect [URL]   stream to a running viewer (default rerun+http://127.0.0.1:9876/proxy)\n  \
                 --serve           serve the web viewer to a browser\n  \
                 --csv FILE.csv    write one CSV row per control step\n  \
                 --report FILE.json  write the run report"
            );
        }
    }
    let live_viewer = spawn || args.connect.is_some() || args.serve;
    // A file needs every sample; a viewer alone may lose some (counted) rather than slow the flight.
    let lossless = args.save.is_some() || args.csv.is_some();
    #[cfg(feature = "viz")]
    let (rerun_opened, serving) = if args.save.is_some() || live_viewer {
        use vskye_viz::logger::{open, LiveTarget, RerunConfig};
        let mut live = Vec::new();
        if spawn {
            live.push(LiveTarget::Spawn {
                port: args.grpc_port,
            });
        }
        if let Some(url) = &args.connect {
            live.push(LiveTarget::Connect { url: url.clone() });
        }
        if args.serve {
            live.push(LiveTarget::Serve {
                bind: args.bind.clone(),
                grpc_port: args.grpc_port,
                web_port: args.web_port,
            });
        }
        let cfg = RerunConfig {
            save: args.save.clone(),
            live,
            log_rate_hz: args
                .log_rate
                .unwrap_or(1.0 / mission.timing.control_period_s),
            quiet: args.quiet,
            // Flown in real time (or a multiple): the viewers' plots scroll over the last minute.
            live_plot_window_s: (!args.fast && (args.speed.is_some() || args.keys || live_viewer))
                .then_some(60.0),
        };
        let opened = open(&cfg, &mission)?;
        if !args.quiet {
            for line in &opened.banner {
                eprintln!("{line}");
            }
        }
        (Some(opened.sink), opened.serving)
    } else {
        (None, None)
    };
    #[cfg(not(feature = "viz"))]
    if args.save.is_some() || live_viewer {
        bail!("--save/--spawn/--connect/--serve: this build has no Rerun support (the `viz` feature is off)");
    }
    let sim = Simulation::new(mission).map_err(|e| anyhow::anyhow!(e))?;
    let mut sinks: Vec<Box<dyn Sink>> = Vec::new();
    if let Some(p) = &args.csv {
        let f = std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?;
        sinks.push(Box::new(CsvSink {
            w: Some(CsvWriter::new(std::io::BufWriter::new(f))?),
            path: p.clone(),
        }));
    }
    #[cfg(feature = "viz")]
    if let Some(s) = rerun_opened {
        sinks.push(Box::new(s));
    }
    if let Some(spec) = &args.fault {
        sinks.push(Box::new(
            vskye_viz::run::FaultSink::parse(spec).map_err(|e| anyhow::anyhow!(e))?,
        ));
    }
    if !args.quiet && !args.keys {
        sinks.push(Box::new(EventPrinter));
    }
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, std::sync::atomic::Ordering::SeqCst))
            .context("installing the Ctrl-C/SIGTERM handler")?;
    }
    let pacing = match args.speed {
        Some(x) => Pacing::Speed(x),
        None if args.keys => Pacing::Speed(1.0),
        // Watching live: real time; only saving: as fast as possible.
        None if live_viewer && !args.fast => Pacing::Speed(1.0),
        None => Pacing::Fast,
    };
    let opts = RunOptions {
        pacing,
        lossless,
        stop: stop.clone(),
        controls: None,
        status: None,
    };
    let result = if args.keys {
        let mission_text = match &args.mission {
            Some(p) => std::fs::read_to_string(p)
                .with_context(|| format!("reading mission {}", p.display()))?,
            None => DEFAULT_MISSION.to_string(),
        };
        let keys = vskye_viz::keyboard::KeysOptions {
            record_script: args.record_script.clone(),
            mission_text,
            show_events: !args.quiet,
        };
        vskye_viz::keyboard::fly(sim, sinks, opts, keys)?
    } else {
        run(sim, sinks, opts)
    };
    if let Some(p) = &args.report {
        let json = serde_json::to_string_pretty(&result.report)?;
        std::fs::write(p, json).with_context(|| format!("writing {}", p.display()))?;
    }
    if !args.quiet {
        out!("{}", result.report.summary());
    }
    for e in &result.sink_errors {
        eprintln!("error: {e}");
    }
    #[cfg(feature = "viz")]
    if let Some(s) = serving {
        if result.report.outcome != vskye_viz::sim::Outcome::Stopped {
            eprintln!(
                "the flight is over; still serving {} (Ctrl-C to stop)",
                s.viewer_url
            );
            s.wait(&stop);
        }
    }
    if !result.sink_errors.is_empty() {
        return Ok(1);
    }
    Ok(0)
}

#[cfg(feature = "viz")]
fn rerun_on_path() -> bool {
    vskye_viz::logger::rerun_on_path()
}

#[cfg(not(feature = "viz"))]
fn rerun_on_path() -> bool {
    false
}

fn main() {
    let cli = Cli::parse();
    let code = match real_main(cli) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            2
        }
    };
    std::process::exit(code);
}

fn real_main(cli: Cli) -> Result<i32> {
    match cli.command {
        None => fly(cli.fly),
        Some(Command::Sweep(a)) => vskye_viz::campaign::cli::sweep_main(a),
        Some(Command::Optimize(a)) => vskye_viz::campaign::cli::optimize_main(a),
        Some(Command::Check { mission }) => {
            // Validates and plans without flying; the first error (file,
            // line, column, field, reason) exits with status 2.
            let m = load_mission(Some(&mission), None, None)?;
            outln!("{}: ok", mission.display());
            out!("{}", vskye_viz::plan::describe(&m));
            if let Err(e) = Simulation::new(m) {
                outln!("  note: valid, but this build cannot fly it yet: {e}");
            }
            Ok(0)
        }
        Some(Command::Trim { airspeed, airframe }) => {
            let af = match airframe {
                Some(p) => vskye_viz::mission::merge_airframe(Some(&read_table(&p)?), None)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?,
                None => vskye_viz::params::Airframe::default(),
            };
            if !(airspeed.is_finite() && airspeed > 0.0) {
                bail!("--airspeed must be a positive speed in m/s, got {airspeed}");
            }
            let text = vskye_viz::trim::trim_report(&af, airspeed)
                .map_err(|e| anyhow::anyhow!("trim at {airspeed} m/s: {e}"))?;
            out!("{text}");
            Ok(0)
        }
        Some(Command::Tune { airframe }) => {
            let af = match airframe {
                Some(p) => vskye_viz::mission::merge_airframe(Some(&read_table(&p)?), None)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?,
                None => vskye_viz::params::Airframe::default(),
            };
            out!(
                "{}",
                vskye_viz::sim::tuned_controller_toml(&af).map_err(|e| anyhow::anyhow!(e))?
            );
            Ok(0)
        }
        Some(Command::Bench { mission, repeat }) => {
            let m = match mission {
                Some(p) => load_mission(Some(&p), None, None)?,
                None => {
                    Mission::from_toml(BENCH_MISSION, "built-in:missions/vtol-steps.toml", None)?
                }
            };
            let (best, sim_s) = bench_flight(&m, repeat)?;
            let steps = sim_s / m.timing.physics_dt_s;
            outln!("mission: {}", m.source);
            outln!("simulated {sim_s:.2} s at {} ms physics ({} RK4 steps), best of {repeat}: {best:.4} s wall", m.timing.physics_dt_s * 1e3, steps as u64);
            outln!(
                "speed: {:.0}× real time, {:.0} ns per physics step (incl. control)",
                sim_s / best,
                best / steps * 1e9
            );
            outln!("RK4 step alone (no controller), best of {repeat}:");
            for f in vskye_viz::bench::kernel_figures(
                &m.airframe,
                m.timing.physics_dt_s,
                200_000,
                repeat,
            ) {
                outln!("  {:<26} {:6.1} ns", f.condition, f.ns_per_step);
            }
            // The mission on sensors and the estimator (issue 10: at most
            // 25 % of the speed), back to back with the flight without
            // them, each best of `repeat`: the sensing alone (sensors and
            // estimator beside the same flight on the truth) and flying
            // on it (a different flight: noise keeps the air moving).
            let mut on = m.clone();
            on.sensors.enabled = true;
            let mut off = m.clone();
            off.sensors.enabled = false;
            // Interleaved, so that a busy moment of a shared machine
            // hits the three alike; best of `repeat` each.
            let mut best = [(f64::INFINITY, 0.0); 3];
            for _ in 0..repeat.max(1) {
                for (i, (mission, observe)) in [(&off, false), (&on, true), (&on, false)]
                    .into_iter()
                    .enumerate()
                {
                    let (wall, sim) = bench_flight_with(mission, 1, observe, true)?;
                    if wall < best[i].0 {
                        best[i] = (wall, sim);
                    }
                }
            }
            let [(off_best, off_sim_s), (obs_best, obs_sim_s), (on_best, on_sim_s)] = best;
            let speed = |sim: f64, wall: f64| sim / wall;
            let off_speed = speed(off_sim_s, off_best);
            outln!(
                "sensors and estimator ({}), back to back, thread CPU time; without: {:.0}× real time",
                if m.sensors.enabled {
                    "as the mission sets them"
                } else {
                    "defaults switched on"
                },
                off_speed,
            );
            for (what, sp) in [
                (
                    "running beside the same flight (the sensing alone)",
                    speed(obs_sim_s, obs_best),
                ),
                (
                    "flown on (controllers on the estimate)",
                    speed(on_sim_s, on_best),
                ),
            ] {
                outln!(
                    "  {what}: {sp:.0}× real time, {:.1} % slower",
                    100.0 * (1.0 - sp / off_speed)
                );
            }
            outln!(
                "  sensors + estimator alone: {:.0} ns per control period",
                vskye_viz::estimator::control_period_cost_ns(
                    &on.sensors,
                    &on.estimator,
                    m.timing.physics_dt_s,
                    m.timing.control_period_s,
                    2000,
                    repeat,
                )
            );
            print_turbulence_cost(&m, repeat)?;
            Ok(0)
        }
    }
}
