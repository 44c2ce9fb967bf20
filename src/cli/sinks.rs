//! The command line's own sinks: the CSV file, the event log on stderr,
//! and the `--fault` testing hook.

use super::csv::CsvWriter;
use anyhow::{anyhow, bail, Context, Result};
use std::path::{Path, PathBuf};
use vskye_core::run::{Sink, SinkError};
use vskye_core::sim::{Report, StepOutput};
use vskye_core::telemetry::EventKind;

/// `--csv`: one row per control step.
pub struct CsvSink {
    w: Option<CsvWriter<std::io::BufWriter<std::fs::File>>>,
    path: PathBuf,
}

impl CsvSink {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> Result<Self> {
        let f =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        Ok(Self {
            w: Some(CsvWriter::new(std::io::BufWriter::new(f))?),
            path: path.to_path_buf(),
        })
    }
}

impl Sink for CsvSink {
    fn name(&self) -> &str {
        "csv"
    }
    fn sample(&mut self, out: &StepOutput) -> Result<(), SinkError> {
        if let Some(w) = &mut self.w {
            w.write(&out.sample)
                .with_context(|| format!("writing {}", self.path.display()))?;
        }
        Ok(())
    }
    fn finish(&mut self, _: &Report, _: u64) -> Result<(), SinkError> {
        if let Some(w) = self.w.take() {
            w.finish()
                .with_context(|| format!("writing {}", self.path.display()))?;
        }
        Ok(())
    }
}

/// Prints events to stderr as they happen (the terminal's event log).
pub struct EventPrinter;

impl Sink for EventPrinter {
    fn name(&self) -> &str {
        "events"
    }
    fn sample(&mut self, out: &StepOutput) -> Result<(), SinkError> {
        for e in &out.events {
            if !matches!(e.kind, EventKind::SetpointChange { .. }) {
                eprintln!("{e}");
            }
        }
        Ok(())
    }
    fn finish(&mut self, _: &Report, _: u64) -> Result<(), SinkError> {
        Ok(())
    }
}

/// A deliberate failure (`--fault`, a testing hook): what happens to the
/// other sinks when one fails mid-flight.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    /// The sink thread panics.
    Panic,
    /// This sink returns an error (and is dropped by the runner).
    Error,
}

/// A sink that fails on purpose at simulated time `at_s`.
pub struct FaultSink {
    fault: Fault,
    at_s: f64,
}

impl FaultSink {
    /// Parses `panic@T` or `error@T` (T in simulated seconds).
    pub fn parse(spec: &str) -> Result<Self> {
        let (kind, at) = spec
            .split_once('@')
            .ok_or_else(|| anyhow!("--fault: expected KIND@SECONDS, got `{spec}`"))?;
        let fault = match kind {
            "panic" => Fault::Panic,
            "error" => Fault::Error,
            other => bail!("--fault: unknown kind `{other}` (panic, error)"),
        };
        let at_s = at
            .parse::<f64>()
            .map_err(|_| anyhow!("--fault: `{at}` is not a time in seconds"))?;
        Ok(Self { fault, at_s })
    }
}

impl Sink for FaultSink {
    fn name(&self) -> &str {
        "fault"
    }
    fn sample(&mut self, out: &StepOutput) -> Result<(), SinkError> {
        if out.sample.t >= self.at_s {
            match self.fault {
                Fault::Panic => panic!("injected fault (--fault) at t = {} s", out.sample.t),
                Fault::Error => {
                    return Err(
                        anyhow!("injected error (--fault) at t = {} s", out.sample.t).into(),
                    )
                }
            }
        }
        Ok(())
    }
    fn finish(&mut self, _: &Report, _: u64) -> Result<(), SinkError> {
        Ok(())
    }
}
