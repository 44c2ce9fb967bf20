//! A flight (`vskye-viz [MISSION] …`, no subcommand): the outputs chosen
//! from the flags, the Rerun viewers opened, the sinks run, the report
//! written and printed.

use super::args::FlyArgs;
use super::sinks::{CsvSink, EventPrinter, FaultSink};
use super::{load_mission, DEFAULT_MISSION};
use anyhow::{bail, Context, Result};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use vskye_core::mission::Mission;
use vskye_core::run::{run, Pacing, RunOptions, RunResult, Sink};
use vskye_core::sim::Simulation;

/// Where the flight goes, as decided from the flags.
struct Outputs {
    /// Start a viewer (`--spawn`, or the default when nothing is given).
    #[cfg_attr(not(feature = "viz"), allow(dead_code))]
    spawn: bool,
    /// A viewer watches live (`--spawn`, `--connect`, `--serve`).
    live_viewer: bool,
}

/// The Rerun side once opened: its sink and, with `--serve`, the server
/// to keep up after the flight.
#[cfg(feature = "viz")]
type Opened = (
    Option<vskye_logger::RerunSink>,
    Option<vskye_logger::Serving>,
);
/// Without the `viz` feature there is nothing to open.
#[cfg(not(feature = "viz"))]
struct Opened;

/// Flies the mission with the outputs the flags ask for; the exit status.
pub fn fly(args: FlyArgs) -> Result<i32> {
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
    if let Some(seed) = args.seed {
        mission.seed = seed;
    }
    if let Some(x) = args.speed {
        if !(x.is_finite() && x > 0.0) {
            bail!("--speed must be a positive factor, got {x}");
        }
    }
    let outputs = choose_outputs(&args)?;
    let opened = open_rerun(&args, &outputs, &mission)?;
    let sim = Simulation::new(mission)?;
    let (sinks, opened) = sinks(&args, opened)?;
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
        None if outputs.live_viewer && !args.fast => Pacing::Speed(1.0),
        None => Pacing::Fast,
    };
    let opts = RunOptions {
        pacing,
        // A file needs every sample; a viewer alone may lose some (counted)
        // rather than slow the flight.
        lossless: args.save.is_some() || args.csv.is_some(),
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
        let keys = super::keys::KeysOptions {
            record_script: args.record_script.clone(),
            mission_text,
            show_events: !args.quiet,
        };
        super::keys::fly(sim, sinks, opts, keys)?
    } else {
        run(sim, sinks, opts)
    };
    finish(&args, &result, opened, &stop)
}

/// `--csv`/`--report` are headless; `--save`/`--spawn`/`--connect`/`--serve`
/// go through Rerun. With none, a viewer is spawned if `rerun` is on PATH;
/// otherwise the flight would go nowhere, which is an error listing them.
fn choose_outputs(args: &FlyArgs) -> Result<Outputs> {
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
    Ok(Outputs {
        spawn,
        live_viewer: spawn || args.connect.is_some() || args.serve,
    })
}

/// Opens the recording file and the live viewers, printing their banner.
#[cfg(feature = "viz")]
fn open_rerun(args: &FlyArgs, outputs: &Outputs, mission: &Mission) -> Result<Opened> {
    use vskye_logger::{open, LiveTarget, RerunConfig};
    if args.save.is_none() && !outputs.live_viewer {
        return Ok((None, None));
    }
    let mut live = Vec::new();
    if outputs.spawn {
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
        notice: |line| eprintln!("{line}"),
        // Flown in real time (or a multiple): the viewers' plots scroll over the last minute.
        live_plot_window_s: (!args.fast
            && (args.speed.is_some() || args.keys || outputs.live_viewer))
            .then_some(60.0),
    };
    let opened = open(&cfg, mission).map_err(viewer_error)?;
    if !args.quiet {
        for line in &opened.banner {
            eprintln!("{line}");
        }
    }
    Ok((Some(opened.sink), opened.serving))
}

#[cfg(not(feature = "viz"))]
fn open_rerun(args: &FlyArgs, outputs: &Outputs, _: &Mission) -> Result<Opened> {
    if args.save.is_some() || outputs.live_viewer {
        bail!("--save/--spawn/--connect/--serve: this build has no Rerun support (the `viz` feature is off)");
    }
    Ok(Opened)
}

/// The sinks of the flight, in the order they get each sample; what is
/// left of `opened` (the server to keep up).
fn sinks(args: &FlyArgs, opened: Opened) -> Result<(Vec<Box<dyn Sink>>, Opened)> {
    let mut sinks: Vec<Box<dyn Sink>> = Vec::new();
    if let Some(p) = &args.csv {
        sinks.push(Box::new(CsvSink::create(p)?));
    }
    #[cfg(feature = "viz")]
    let opened = {
        let (rec, serving) = opened;
        if let Some(s) = rec {
            sinks.push(Box::new(s));
        }
        (None, serving)
    };
    if let Some(spec) = &args.fault {
        sinks.push(Box::new(FaultSink::parse(spec)?));
    }
    if !args.quiet && !args.keys {
        sinks.push(Box::new(EventPrinter));
    }
    Ok((sinks, opened))
}

/// The report written and printed, the sinks' errors, `--serve` kept up
/// until Ctrl-C; the exit status.
fn finish(args: &FlyArgs, result: &RunResult, opened: Opened, stop: &AtomicBool) -> Result<i32> {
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
    if let (_, Some(s)) = opened {
        if result.report.outcome != vskye_core::sim::Outcome::Stopped {
            eprintln!(
                "the flight is over; still serving {} (Ctrl-C to stop)",
                s.viewer_url
            );
            s.wait(stop);
        }
    }
    #[cfg(not(feature = "viz"))]
    let _ = (opened, stop);
    if !result.sink_errors.is_empty() {
        return Ok(1);
    }
    Ok(0)
}

/// A logger error with the flag that asked for that destination and what
/// to do instead (the library's messages name no flag).
#[cfg(feature = "viz")]
pub fn viewer_error(e: vskye_logger::Error) -> anyhow::Error {
    use vskye_logger::{Error as E, Port, INSTALL_HINT};
    let (flag, hint) = match &e {
        E::LogRate { .. } => ("--log-rate", String::new()),
        E::FileIsDirectory(_) | E::NoDirectory(_) | E::Create { .. } => ("--save", String::new()),
        E::NotAViewerUrl { .. } => ("--connect", String::new()),
        E::Unreachable { .. } => (
            "--connect",
            format!(
                ".\n  Start one with `rerun` (install it with `{INSTALL_HINT}`), or use --spawn to \
                 start one, --serve for a browser, or --save FILE.rrd"
            ),
        ),
        E::NoViewerOnPath => (
            "--spawn",
            format!(".\n  Install it with `{INSTALL_HINT}`, or use --save FILE.rrd / --serve"),
        ),
        E::Spawn(_) => ("--spawn", format!(".\n  Install it with `{INSTALL_HINT}`")),
        E::ViewerExited | E::ViewerSilent(_) => (
            "--spawn",
            format!(
                " (no display? use --serve to view in a browser, or --save FILE.rrd).\n  \
                 Is it the right version? `{INSTALL_HINT}`"
            ),
        ),
        E::NoWebViewer => (
            "--serve",
            "; rebuild with default features, or use --save FILE.rrd, --spawn or --connect".into(),
        ),
        E::Listen { which, .. } => (
            "--serve",
            format!(
                " (another viewer running? choose another {})",
                match which {
                    Port::Grpc => "--grpc-port",
                    Port::Web => "--web-port",
                }
            ),
        ),
        E::WebViewer(_) => ("--serve", String::new()),
        E::Finish { .. } | E::Stream(_) | E::Columns(_) => return anyhow::Error::new(e),
    };
    anyhow::anyhow!("{flag}: {:#}{hint}", anyhow::Error::new(e))
}

#[cfg(feature = "viz")]
fn rerun_on_path() -> bool {
    vskye_logger::rerun_on_path()
}

#[cfg(not(feature = "viz"))]
fn rerun_on_path() -> bool {
    false
}
