//! What can go wrong flying, merging and writing a campaign or a study
//! (the file's own problems are [`CampaignError`]s, located in it).

use super::edit::EditError;
use super::output::OutputError;
use super::spec::{CampaignError, MissionTableError};
use crate::sim::SimError;
use std::path::PathBuf;

/// Why a campaign or a study stopped.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The campaign or study file, at its line and field.
    #[error(transparent)]
    File(#[from] CampaignError),
    /// The nominal flight, which gives every run's columns, does not load
    /// or cannot be flown.
    #[error("the nominal flight: {0}")]
    Nominal(MissionTableError),
    /// A mission that loads but cannot be flown.
    #[error(transparent)]
    NotFlyable(#[from] SimError),
    /// The rayon pool would not start.
    #[error("starting the thread pool")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// Creating, reading or writing a file or directory.
    #[error("{action} {}", path.display())]
    Io {
        /// "creating", "reading" or "writing".
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A shard's `runs.csv` or `summary.json` that cannot be merged.
    #[error("{}: {reason}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// What is wrong in it.
        reason: OutputError,
    },
    /// `merge` given no directory.
    #[error("no shard directories to merge")]
    NoShards,
    /// The same run in two shards.
    #[error("run {0} is in more than one shard")]
    DuplicateRun(u64),
    /// A run no shard has.
    #[error("run {run} is missing: is a shard missing? ({planned} runs planned)")]
    MissingRun {
        /// The first run index missing.
        run: u64,
        /// Runs the campaign planned.
        planned: u64,
    },
    /// Fewer runs than planned.
    #[error("{found} of {planned} runs: is a shard missing?")]
    RunCount {
        /// Runs the shards hold.
        found: u64,
        /// Runs the campaign planned.
        planned: u64,
    },
    /// A study's edit of the mission table that does not apply.
    #[error("editing the mission: {0}")]
    Edit(#[from] EditError),
    /// A table that does not print as TOML.
    #[error("writing TOML")]
    Toml(#[from] toml::ser::Error),
    /// The Nelder-Mead solver (argmin) failed.
    #[error("the optimiser: {0}")]
    Optimizer(String),
    /// A study whose budget allowed no flight.
    #[error("the study flew no evaluation")]
    NoEvaluation,
    /// A campaign or convergence recording (written by the logger).
    #[error("recording {}", path.display())]
    Recording {
        /// The recording's file.
        path: PathBuf,
        /// The logger's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl Error {
    /// An I/O error on `path`; `action` is "creating", "reading", "writing".
    pub fn io(
        action: &'static str,
        path: impl Into<PathBuf>,
    ) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Error::Io {
            action,
            path,
            source,
        }
    }
}

/// A `K/N` shard that is not one (1 ≤ K ≤ N).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("expected K/N with 1 ≤ K ≤ N (e.g. 2/8), got `{0}`")]
pub struct ShardError(pub String);
