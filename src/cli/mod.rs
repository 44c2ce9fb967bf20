//! The terminal side of `vskye-viz`: the arguments, the subcommands'
//! bodies, the sinks only a command line has (CSV file, event log, the
//! `--fault` hook), the keyboard's terminal session, opening the viewers,
//! and the benchmark's driver.
//!
//! A module tree of the binary (`mod cli;` in `main.rs`), not of the
//! library: the library is the simulator (mission in, samples and a report
//! out, typed errors that name no flag), and everything that knows a flag,
//! a terminal or an exit status lives here, with `anyhow` for the context
//! chains the binary prints.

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

mod args;
mod bench;
mod campaign;
mod compare;
mod compare_keys;
mod csv;
mod fly;
mod keys;
mod progress;
mod sinks;

pub use args::Cli;
use args::Command;

use anyhow::{bail, Context, Result};
use std::path::Path;
use vskye_core::mission::{GainSet, LoadOptions, Mission};
use vskye_core::sim::Simulation;

/// The paper's complete flight, flown when no mission is given.
const DEFAULT_MISSION: &str = include_str!("../../missions/paper-complete.toml");
const DEFAULT_MISSION_NAME: &str = "built-in:missions/paper-complete.toml";

/// Runs the command; the exit status.
pub fn main(cli: Cli) -> Result<i32> {
    match cli.command {
        None => fly::fly(cli.fly),
        Some(Command::Sweep(a)) => campaign::sweep_main(a),
        Some(Command::Optimize(a)) => campaign::optimize_main(a),
        Some(Command::Compare(a)) => compare::main(a),
        Some(Command::Check { mission }) => {
            // Validates and plans without flying; the first error (file,
            // line, column, field, reason) exits with status 2.
            let m = load_mission(Some(&mission), None, None)?;
            outln!("{}: ok", mission.display());
            out!("{}", vskye_core::plan::describe(&m));
            if let Err(e) = Simulation::new(m) {
                outln!("  note: valid, but this build cannot fly it yet: {e}");
            }
            Ok(0)
        }
        Some(Command::Trim { airspeed, airframe }) => {
            let af = load_airframe(airframe.as_deref())?;
            if !(airspeed.is_finite() && airspeed > 0.0) {
                bail!("--airspeed must be a positive speed in m/s, got {airspeed}");
            }
            let text = vskye_core::trim::trim_report(&af, airspeed)
                .map_err(|e| anyhow::anyhow!("trim at {airspeed} m/s: {e}"))?;
            out!("{text}");
            Ok(0)
        }
        Some(Command::Tune { airframe, margins }) => {
            let af = load_airframe(airframe.as_deref())?;
            if margins {
                out!("{}", margins_text(&af)?);
                return Ok(0);
            }
            out!(
                "{}",
                vskye_core::sim::tuned_controller_toml(&af).map_err(|e| anyhow::anyhow!(e))?
            );
            Ok(0)
        }
        Some(Command::Bench { mission, repeat }) => bench::main(mission.as_deref(), repeat),
    }
}

/// `tune --margins`: the tuned gains of `af` flown on it and on the
/// corners of the robust campaign's dispersion box.
fn margins_text(af: &vskye_core::params::Airframe) -> Result<String> {
    use vskye_core::autopilot::{fixed_wing::FixedWingGains, margins, vtol::VtolGains};
    let fw =
        FixedWingGains::tuned(af).map_err(|e| anyhow::anyhow!("the fixed-wing design: {e}"))?;
    let ts = vskye_core::params::Timing::default().control_period_s;
    let b = margins::DispersionBox::default();
    let rows = margins::margins(&VtolGains::tuned(af), &fw, af, &b, ts)
        .map_err(|e| anyhow::anyhow!("the design point: {e}"))?;
    let ((s_lo, s_hi), (m_lo, m_hi)) = b.lags_s;
    Ok(format!(
        "Margins of the tuned loops (each broken at its controller's output, inner loops\n\
         closed: docs/control.md#margins). Box: mass ±{:.0} %, x_ac ±{} mm, inertia\n\
         ±{:.0} %, lift slope ±{:.0} %, servo lag {}-{} ms with motor lag {}-{} ms (32 corners).\n\n{}",
        100.0 * b.mass,
        1e3 * b.x_ac_m,
        100.0 * b.inertia,
        100.0 * b.cl_alpha,
        1e3 * s_lo,
        1e3 * s_hi,
        1e3 * m_lo,
        1e3 * m_hi,
        margins::margins_table(&rows)
    ))
}

/// `--airframe FILE.toml` over the default airframe.
fn load_airframe(path: Option<&Path>) -> Result<vskye_core::params::Airframe> {
    match path {
        Some(p) => vskye_core::mission::merge_airframe(Some(&read_table(p)?), None)
            .map_err(|e| anyhow::anyhow!("{}: {e}", p.display())),
        None => Ok(vskye_core::params::Airframe::default()),
    }
}

fn read_table(path: &Path) -> Result<toml::Table> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    text.parse::<toml::Table>().map_err(|e| {
        let loc = e
            .span()
            .map(|s| vskye_core::mission::line_col(&text, s.start));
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
