//! The Rerun logger: a [`Sink`] that turns the simulation's samples into a
//! Rerun recording, written to an `.rrd` file (`--save`), streamed to a
//! viewer (`--spawn`, `--connect`) or served to a browser (`--serve`), in any
//! combination.
//!
//! # Threads, batching and losses
//!
//! The sink runs on the runner's sink thread (see [`vskye_core::run`]). It keeps
//! one [`RecordingStream`] per destination kind: a file stream and a live
//! stream (all viewers), each with its own batching. Per-sample data (pose,
//! rotors, thrust, setpoint, the plots) is collected in columns and sent with
//! `send_columns` in chunks: large ones for the file (every
//! [`FILE_CHUNK_ROWS`] rows or [`FILE_FLUSH_WALL`] of wall time), small ones
//! for the viewers (every [`LIVE_FLUSH_WALL`]). The samples are decimated to
//! the log rate (`--log-rate`, default: every control step); events are never
//! decimated.
//!
//! A viewer never holds anything up: each viewer is fed through a bounded
//! queue drained by its own thread ([`Forwarder`]); when the queue is full
//! (the viewer cannot keep up) the chunk is dropped and counted, and a viewer
//! that goes away is noticed and reported while the flight and the file go
//! on. The file stream is lossless: the runner blocks the simulation rather
//! than drop a sample when a file is written.
//!
//! # Ending
//!
//! [`Sink::finish`] (normal end, Ctrl-C, SIGTERM, crash, duration cap) and
//! `Drop` (a panic, a sink error) flush the pending rows and drop the file
//! stream, which writes the `.rrd` footer. Only an uncatchable kill
//! (SIGKILL, power loss) leaves a file without its footer; `rerun rrd
//! optimize in.rrd > fixed.rrd` recovers the chunks written up to then.
//!
//! # The recording
//!
//! Timeline `sim_time` (simulated seconds). World `world` in NED (x north,
//! y east, z down, origin at the NED origin of the mission, the take-off
//! point); entity paths are listed in [`paths`]. Angles in the plots are in
//! degrees. A default layout (blueprint) is sent with the data.

use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_sdk_types::blueprint::archetypes as bpa;
use rerun::external::re_sdk_types::blueprint::components as bpc;
use rerun::external::re_uri;
use rerun::sink::{GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};
use rerun::{
    Arrows3D, AsComponents, Asset3D, BarChart, Boxes3D, Color, LineStrips2D, LineStrips3D, Mesh3D,
    Points2D, Points3D, Quaternion, RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines,
    StateChange, StateConfiguration, TextDocument, TextLog, TextLogLevel, TimeColumn, Transform3D,
    ViewCoordinates,
};
use std::fmt::Write as _;
#[cfg(feature = "serve")]
use std::net::TcpListener;
use std::net::{TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use vskye_core::mission::{Mission, Phase};
use vskye_core::run::{Sink, SinkError};
use vskye_core::sim::{Report, StepOutput};
use vskye_core::telemetry::{Event, EventKind, Level, Mode, Sample};

/// Application id of every recording (the viewer matches blueprints by it).
pub const APP_ID: &str = "vskye-viz";
/// The timeline of every temporal row.
pub const TIMELINE: &str = "sim_time";
/// Default gRPC port of a viewer (`--spawn`, `--serve`).
pub const DEFAULT_GRPC_PORT: u16 = 9876;
/// Default port of the served web viewer (`--serve`).
pub const DEFAULT_WEB_PORT: u16 = 9090;
/// Default `--connect` URL.
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";
/// How to install a viewer matching this build.
pub const INSTALL_HINT: &str = "pip install rerun-sdk==0.36.3";
/// Thrust arrows: metres of arrow per newton.
pub const THRUST_M_PER_N: f32 = 0.1;
/// Length of the wind arrow per m/s of air velocity (m).
pub const WIND_M_PER_M_S: f32 = 0.5;
/// Rows per file chunk (at 50 Hz: 82 s).
pub const FILE_CHUNK_ROWS: usize = 4096;
/// The file is also flushed this often (wall time), so that little is lost
/// on a kill and a viewer tailing the file sees progress.
pub const FILE_FLUSH_WALL: Duration = Duration::from_secs(2);
/// Viewers get a chunk this often (wall time).
pub const LIVE_FLUSH_WALL: Duration = Duration::from_millis(40);
/// Chunks queued per viewer before chunks are dropped.
pub const LIVE_QUEUE: usize = 8192;
/// Trajectory: a point every this many simulated seconds...
const TRAJ_DT: f64 = 0.1;
/// ... in segment entities of this many points (only the last one grows).
const TRAJ_SEGMENT: usize = 25;

mod angles;
mod blueprint;
pub mod campaign;
pub mod campaign_layout;
pub mod compare;
mod corridor;
mod error;
mod follow;
mod live;
mod modes;
mod opening;
pub mod paths;
mod plots;
mod rows;
mod scene;
mod sensed;
mod sink;
mod spectra;

use angles::{Angles, Unwrap};
use blueprint::*;
pub use corridor::*;
pub use error::{Error, Port};
use follow::Follow;

/// The logger's results: its own [`Error`] unless said otherwise.
type Result<T, E = Error> = std::result::Result<T, E>;
use live::*;
use modes::*;
pub use modes::{ROTOR_BORNE_ESTIMATE_PLOTS, ROTOR_BORNE_PLOTS, WING_BORNE_PLOTS};
pub use opening::*;
pub use plots::mode_color;
use plots::*;
use rows::*;
use scene::*;
pub use sink::RerunSink;
use sink::*;

#[cfg(test)]
mod tests {
    use super::*;

    /// A viewer that takes `delay` per message while `slow` is set.
    struct SlowSink {
        slow: Arc<AtomicBool>,
        received: Arc<AtomicU64>,
    }

    impl LogSink for SlowSink {
        fn send(&self, _msg: LogMsg) {
            if self.slow.load(Ordering::SeqCst) {
                std::thread::sleep(Duration::from_millis(2));
            }
            self.received.fetch_add(1, Ordering::SeqCst);
        }
        fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
            Ok(())
        }
    }

    fn some_msg() -> LogMsg {
        let (rec, storage) = RecordingStreamBuilder::new("test").memory().unwrap();
        rec.set_duration_secs(TIMELINE, 1.0);
        rec.log("x", &Points3D::new([[0.0_f32, 0.0, 0.0]])).unwrap();
        rec.flush_blocking().unwrap();
        storage
            .take()
            .into_iter()
            .find(|m| matches!(m, LogMsg::ArrowMsg(..)))
            .unwrap()
    }

    #[test]
    fn a_slow_viewer_never_blocks_and_drops_are_counted() {
        let slow = Arc::new(AtomicBool::new(true));
        let received = Arc::new(AtomicU64::new(0));
        let stats = Arc::new(LiveStats::default());
        let sink = SlowSink {
            slow: slow.clone(),
            received: received.clone(),
        };
        let fw = Forwarder::new(Inner::Other(Box::new(sink)), stats.clone());
        let msg = some_msg();
        let n = LIVE_QUEUE as u64 + 2000;
        let start = Instant::now();
        for _ in 0..n {
            fw.send(msg.clone());
        }
        // 2 ms per message would be > 20 s if `send` waited for the viewer.
        assert!(
            start.elapsed() < Duration::from_secs(2),
            "send blocked: {:?}",
            start.elapsed()
        );
        let dropped = stats.dropped_msgs.load(Ordering::SeqCst);
        assert!(dropped > 0, "a full queue drops");
        assert_eq!(
            stats.dropped_rows.load(Ordering::SeqCst),
            dropped,
            "one row per message"
        );
        slow.store(false, Ordering::SeqCst);
        fw.flush_blocking(Duration::from_secs(10)).unwrap();
        assert_eq!(
            received.load(Ordering::SeqCst) + dropped,
            n,
            "everything is either sent or counted"
        );
    }

    #[test]
    fn every_mode_has_its_own_colour() {
        let colors: Vec<u32> = Mode::ALL.iter().map(|m| mode_color(*m).0 .0).collect();
        for (i, a) in colors.iter().enumerate() {
            for b in &colors[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }

    #[test]
    fn thrust_sense_and_rotor_frame() {
        // The rotor frame is the body frame rotated about y_B by λ: its x axis
        // is the rotor axis (cos λ, 0, -sin λ).
        let q = quat_about_y(0.3);
        let [x, y, z, w] = q.0;
        let uq = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            w as f64, x as f64, y as f64, z as f64,
        ));
        let axis = uq * nalgebra::Vector3::x();
        assert!((axis - vskye_core::rotors::rotor_axis_body(0.3)).norm() < 1e-6);
    }

    #[test]
    fn the_layout_builds_and_names_its_nodes_like_uuids() {
        let m = vskye_core::mission::Mission::from_toml(
            include_str!("../../../missions/vtol-steps.toml"),
            "vtol-steps.toml",
            None,
        )
        .unwrap();
        for window in [None, Some(60.0)] {
            let msgs = blueprint(&m, window).unwrap().msgs;
            assert!(matches!(msgs.first(), Some(LogMsg::SetStoreInfo(_))));
            assert!(msgs.len() > 10);
        }
        let s = uuid_str(&[0xab; 16]);
        assert_eq!(s.len(), 36);
        assert_eq!(s.matches('-').count(), 4);
        let p = plan(&m);
        assert_eq!(
            p.path.len(),
            p.points.len() + 1,
            "the path starts at the initial position"
        );
    }
}
