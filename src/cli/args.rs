//! The command line's arguments (clap).

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Flies the V-Skye tilt-rotor tail-sitter in simulation and streams the
/// flight to the Rerun viewer, live or to an .rrd file.
#[derive(Parser, Debug)]
#[command(name = "vskye-viz", version, args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub fly: FlyArgs,
}

#[derive(Subcommand, Debug)]
pub enum Command {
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
        /// Print each loop's gain, phase and delay margins at the design
        /// point and their worst over a box of airframe dispersions
        /// instead of the gains.
        #[arg(long)]
        margins: bool,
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
    Sweep(super::campaign::SweepArgs),
    /// Optimise mission parameters over a campaign.
    Optimize(super::campaign::OptimizeArgs),
    /// Fly missions (and values of `--vary` keys) in parallel and compare
    /// them in one recording.
    Compare(super::compare::CompareArgs),
}

#[derive(Args, Debug)]
pub struct FlyArgs {
    /// Mission file (TOML); default: the built-in mission.
    pub mission: Option<PathBuf>,
    /// Run as fast as possible (default when no live viewer is attached).
    #[arg(long)]
    pub fast: bool,
    /// Run at this many times wall-clock speed.
    #[arg(long, conflicts_with = "fast")]
    pub speed: Option<f64>,
    /// Cap the flight at this many simulated seconds.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Write a CSV row per control step.
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Write the run report as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Airframe parameters (TOML), applied under the mission's [airframe].
    #[arg(long, value_name = "FILE.toml")]
    pub airframe: Option<PathBuf>,
    /// Gain set: `tuned` or `published` (overrides the mission).
    #[arg(long)]
    pub gains: Option<String>,
    /// Seed of the flight's random processes (turbulence, sensors), instead
    /// of the mission's `seed`: the same seed flies the same flight.
    #[arg(long, value_parser = clap::value_parser!(u64).range(..=i64::MAX as u64))]
    pub seed: Option<u64>,
    /// Don't print events and the summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Fly live from the keyboard, in real time unless --speed; `?` shows the keys.
    #[arg(long, conflicts_with = "fast")]
    pub keys: bool,
    /// With --keys: write the session as a mission that replays it exactly.
    #[arg(long, value_name = "FILE.toml", requires = "keys")]
    pub record_script: Option<PathBuf>,
    /// Save the flight as a Rerun recording (open it with `rerun FILE.rrd`).
    #[arg(long, value_name = "FILE.rrd", help_heading = "Rerun viewer")]
    pub save: Option<PathBuf>,
    /// Start a local Rerun viewer and stream the flight to it (real time unless --speed/--fast).
    #[arg(long, help_heading = "Rerun viewer")]
    pub spawn: bool,
    /// Stream to a running Rerun viewer [default: rerun+http://127.0.0.1:9876/proxy].
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = DEFAULT_CONNECT_URL, help_heading = "Rerun viewer")]
    pub connect: Option<String>,
    /// Serve the web viewer and the data (view a headless machine from a browser); keeps
    /// serving after the flight until Ctrl-C.
    #[arg(long, help_heading = "Rerun viewer")]
    pub serve: bool,
    /// Address --serve listens on (0.0.0.0 for other machines).
    #[arg(
        long,
        value_name = "IP",
        default_value = "127.0.0.1",
        help_heading = "Rerun viewer"
    )]
    pub bind: String,
    /// gRPC port of the viewer for --spawn and --serve.
    #[arg(
        long,
        value_name = "PORT",
        default_value_t = 9876,
        help_heading = "Rerun viewer"
    )]
    pub grpc_port: u16,
    /// HTTP port of the web viewer for --serve.
    #[arg(
        long,
        value_name = "PORT",
        default_value_t = 9090,
        help_heading = "Rerun viewer"
    )]
    pub web_port: u16,
    /// Samples per simulated second in the recording [default: every control step, 50 Hz].
    #[arg(long, value_name = "HZ", help_heading = "Rerun viewer")]
    pub log_rate: Option<f64>,
    /// Testing hook: fail on purpose (`panic@SECONDS` in the sink thread, `error@SECONDS`).
    #[arg(long, hide = true, value_name = "KIND@SECONDS")]
    pub fault: Option<String>,
}

pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

impl FlyArgs {
    /// `--connect missions/x.toml`: the default URL, and that mission.
    pub fn connect_fixed(mut self) -> Self {
        if let Some(v) = &self.connect {
            if self.mission.is_none() && !v.contains("://") {
                self.mission = Some(PathBuf::from(v));
                self.connect = Some(DEFAULT_CONNECT_URL.into());
            }
        }
        self
    }
}
