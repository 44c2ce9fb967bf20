//! What can go wrong opening a recording or a live viewer. The messages
//! say what failed, not which command-line flag asked for it: the binary
//! knows that and adds the flag and its hints.

use std::path::PathBuf;

/// The two ports a served viewer listens on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Port {
    Grpc,
    Web,
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(
        "the log rate must be in (0, {max_hz}] Hz (the control rate of this mission), got {got_hz}"
    )]
    LogRate { got_hz: f64, max_hz: f64 },
    #[error("{} is a directory", .0.display())]
    FileIsDirectory(PathBuf),
    #[error("the directory {} does not exist", .0.display())]
    NoDirectory(PathBuf),
    #[error("cannot create {}", path.display())]
    Create {
        path: PathBuf,
        #[source]
        source: rerun::RecordingStreamError,
    },
    #[error(
        "`{url}` is not a Rerun gRPC URL ({reason}); expected e.g. {}",
        super::DEFAULT_CONNECT_URL
    )]
    NotAViewerUrl { url: String, reason: String },
    #[error("cannot reach a Rerun viewer at {url}")]
    Unreachable {
        url: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot start the Rerun viewer: no `rerun` executable on PATH")]
    NoViewerOnPath,
    #[error("cannot start the Rerun viewer")]
    Spawn(#[source] rerun::SpawnError),
    #[error("started `rerun`, but it exited at once (its message is above)")]
    ViewerExited,
    #[error("started `rerun`, but it did not open port {0} within 20 s")]
    ViewerSilent(u16),
    #[error("this build has no web viewer (the `serve` feature is off)")]
    NoWebViewer,
    #[error("cannot listen on {bind}:{port}")]
    Listen {
        bind: String,
        port: u16,
        which: Port,
        #[source]
        source: std::io::Error,
    },
    #[error("starting the web viewer")]
    WebViewer(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// A flush that must complete: the file's last chunks, the layout.
    #[error("{what}")]
    Finish {
        what: String,
        #[source]
        source: rerun::sink::SinkFlushError,
    },
    #[error(transparent)]
    Stream(#[from] rerun::RecordingStreamError),
    /// Plot columns that do not serialise (a bug, not a user error).
    #[error(transparent)]
    Columns(#[from] rerun::SerializationError),
}
