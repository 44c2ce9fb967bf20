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
    Arrows3D, AsComponents, Asset3D, Color, LineStrips2D, LineStrips3D, Mesh3D, Points2D, Points3D,
    Quaternion, RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines, StateChange,
    StateConfiguration, TextDocument, TextLog, TextLogLevel, TimeColumn, Transform3D,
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

mod blueprint;
pub mod campaign;
mod corridor;
mod error;
mod live;
mod modes;
mod opening;
pub mod paths;
mod plots;
mod scene;
mod sensed;

use blueprint::*;
pub use corridor::*;
pub use error::{Error, Port};

/// The logger's results: its own [`Error`] unless said otherwise.
type Result<T, E = Error> = std::result::Result<T, E>;
use live::*;
use modes::*;
pub use modes::{ROTOR_BORNE_ESTIMATE_PLOTS, ROTOR_BORNE_PLOTS, WING_BORNE_PLOTS};
pub use opening::*;
pub use plots::mode_color;
use plots::*;
use scene::*;

// ---------------------------------------------------------------------------
// The sink.

/// The trajectory as segment entities of at most [`TRAJ_SEGMENT`] points.
struct Trajectory {
    index: usize,
    mode: Option<Mode>,
    points: Vec<[f32; 3]>,
    last_t: f64,
}

impl Trajectory {
    fn path(&self) -> String {
        format!(
            "{}/{}/{:04}",
            paths::TRAJECTORY,
            self.mode.map_or("none", Mode::name),
            self.index
        )
    }
}

/// The Rerun sink. Build it with [`open`].
pub struct RerunSink {
    file: Option<Dest>,
    live: Option<Dest>,
    save: Option<PathBuf>,
    live_stats: Arc<LiveStats>,
    live_gone_reported: bool,
    live_names: Vec<String>,
    log_rate_hz: f64,
    next_log_t: f64,
    logged_rows: u64,
    traj: Trajectory,
    held: Held,
    /// The last sample, when the log rate skipped it.
    unlogged: Option<Sample>,
    mode: Option<Mode>,
    last_t: f64,
    quiet: bool,
    notice: fn(&str),
    /// The flown path on the transition corridor.
    flown: Flown,
}

impl RerunSink {
    fn dests(&mut self) -> impl Iterator<Item = &mut Dest> {
        self.file.iter_mut().chain(self.live.iter_mut())
    }

    fn each(&mut self, t: f64, f: impl Fn(&RecordingStream) -> Result<()>) -> Result<()> {
        for d in self.dests() {
            d.rec.set_duration_secs(TIMELINE, t);
            f(&d.rec)?;
        }
        Ok(())
    }

    fn log_event(&mut self, e: &Event) -> Result<()> {
        let level = match e.level {
            Level::Debug => TextLogLevel::DEBUG,
            Level::Info => TextLogLevel::INFO,
            Level::Warning => TextLogLevel::WARN,
            Level::Critical => TextLogLevel::CRITICAL,
        };
        let color = match &e.kind {
            EventKind::Crash { .. } => Some(rgb(255, 60, 60)),
            EventKind::ModeChange { to, .. } => Some(mode_color(*to)),
            EventKind::Touchdown { .. } | EventKind::LiftOff => Some(rgb(255, 205, 50)),
            _ => None,
        };
        let text = e.kind.to_string();
        self.each(e.t, |rec| {
            let mut log = TextLog::new(text.as_str()).with_level(level);
            if let Some(c) = color {
                log = log.with_color(c);
            }
            rec.log(paths::EVENTS, &log)?;
            Ok(())
        })?;
        match &e.kind {
            EventKind::ModeChange { to, .. } => self.log_mode(e.t, *to)?,
            EventKind::PhaseStart { name, .. } => {
                let name = name.clone();
                self.each(e.t, |rec| {
                    Ok(rec.log(paths::PHASE, &StateChange::single(name.as_str()))?)
                })?;
            }
            _ => {}
        }
        Ok(())
    }

    fn log_mode(&mut self, t: f64, mode: Mode) -> Result<()> {
        if self.mode != Some(mode) {
            self.each(t, |rec| {
                Ok(rec.log(paths::MODE, &StateChange::single(mode.name()))?)
            })?;
            self.mode = Some(mode);
        }
        Ok(())
    }

    fn log_segment(&mut self, t: f64) -> Result<()> {
        let path = self.traj.path();
        let strip = self.traj.points.clone();
        let last = *strip.last().unwrap_or(&[0.0; 3]);
        let drop_line = [last, [last[0], last[1], 0.0]];
        let label = format!("h {:.1} m", -last[2]);
        self.each(t, |rec| {
            rec.log(
                path.as_str(),
                &LineStrips3D::update_fields().with_strips([strip.clone()]),
            )?;
            rec.log(
                paths::ALTITUDE_LINE,
                &LineStrips3D::update_fields()
                    .with_strips([drop_line])
                    .with_labels([label.as_str()]),
            )?;
            Ok(())
        })
    }

    fn start_segment(&mut self, t: f64, mode: Mode, first: Vec<[f32; 3]>) -> Result<()> {
        if self.traj.mode.is_some() {
            self.traj.index += 1;
        }
        self.traj.mode = Some(mode);
        self.traj.points = first;
        let path = self.traj.path();
        let style = LineStrips3D::update_fields()
            .with_colors([mode_color(mode)])
            .with_radii([-2.0_f32]);
        for d in self.dests() {
            d.rec.log_static(path.as_str(), &style)?;
        }
        self.log_segment(t)
    }

    fn trajectory(&mut self, s: &Sample) -> Result<()> {
        let p = f3(&s.state.p_ned);
        if self.traj.mode != Some(s.mode) {
            if self.traj.mode.is_some() {
                self.traj.points.push(p);
                self.log_segment(s.t)?;
            }
            self.traj.last_t = s.t;
            return self.start_segment(s.t, s.mode, vec![p]);
        }
        if s.t - self.traj.last_t >= TRAJ_DT - 1e-9 || 1.0 / self.log_rate_hz >= TRAJ_DT {
            self.traj.last_t = s.t;
            self.traj.points.push(p);
            self.log_segment(s.t)?;
            if self.traj.points.len() >= TRAJ_SEGMENT {
                let mode = s.mode;
                self.start_segment(s.t, mode, vec![p])?;
            }
        }
        Ok(())
    }

    fn due(&mut self, s: &Sample) -> bool {
        if s.t + 1e-9 >= self.next_log_t {
            let n = (s.t * self.log_rate_hz + 1e-6).floor() + 1.0;
            self.next_log_t = n / self.log_rate_hz;
            true
        } else {
            false
        }
    }

    fn log_row(&mut self, s: &Sample) -> Result<()> {
        self.logged_rows += 1;
        self.trajectory(s)?;
        self.log_flown(s)?;
        let sp = controlled(s).then(|| f3(&s.refs.p_ned));
        let sp_changed = (self.held.setpoint != Some(sp)).then(|| {
            self.held.setpoint = Some(sp);
            sp
        });
        for (i, delta) in [s.actual.delta_r, s.actual.delta_l].into_iter().enumerate() {
            let pull = delta < 0.0;
            if self.held.pull[i] != Some(pull) {
                self.held.pull[i] = Some(pull);
                let c = if pull { PULL } else { PUSH };
                let path = format!("{}/thrust", [paths::ROTOR_R, paths::ROTOR_L][i]);
                self.each(s.t, |rec| {
                    Ok(rec.log(
                        path.as_str(),
                        &Arrows3D::update_fields().with_colors([rgb(c.0, c.1, c.2)]),
                    )?)
                })?;
            }
        }
        for d in self.dests() {
            d.rows.push(s, sp_changed);
            d.maybe_flush()?;
        }
        Ok(())
    }

    fn report_live(&mut self) {
        if !self.live_gone_reported && self.live_stats.gone.load(Ordering::Relaxed) {
            self.live_gone_reported = true;
            (self.notice)(&format!(
                "warning: the live viewer ({}) went away at t = {:.2} s; the flight goes on{}",
                self.live_names.join(", "),
                self.last_t,
                if self.file.is_some() {
                    " and the recording file is still written"
                } else {
                    ""
                }
            ));
        }
    }

    /// Flushes everything and closes the streams (writes the file footer).
    fn close(&mut self) -> Result<()> {
        let mut first_err = None;
        for d in self.dests() {
            if let Err(e) = d.flush() {
                first_err.get_or_insert(e);
            }
        }
        if let Some(d) = self.file.take() {
            d.rec.flush_blocking().map_err(|source| Error::Finish {
                what: self.save_name(),
                source,
            })?;
            // Dropping the last handle finishes the file and writes its footer.
            drop(d);
        }
        if let Some(d) = self.live.take() {
            let _ = d.rec.flush_with_timeout(Duration::from_secs(5));
            drop(d);
        }
        first_err.map_or(Ok(()), Err)
    }

    fn save_name(&self) -> String {
        self.save.as_ref().map_or("the recording".into(), |p| {
            format!("writing {}", p.display())
        })
    }
}

impl Sink for RerunSink {
    fn name(&self) -> &str {
        "rerun"
    }

    fn sample(&mut self, out: &StepOutput) -> Result<(), SinkError> {
        let s = &out.sample;
        self.last_t = s.t;
        if self.mode.is_none() {
            self.log_mode(s.t, s.mode)?;
        }
        for e in &out.events {
            self.log_event(e)?;
        }
        if self.due(s) {
            self.log_row(s)?;
            self.unlogged = None;
        } else {
            // Kept so that the last state is in the recording whatever the log rate.
            self.unlogged = Some(s.clone());
        }
        self.report_live();
        Ok(())
    }

    fn finish(&mut self, report: &Report, dropped: u64) -> Result<(), SinkError> {
        if let Some(s) = self.unlogged.take() {
            self.log_row(&s)?;
        }
        let t = report.sim_time_s.max(self.last_t);
        let mut text = String::new();
        let _ = writeln!(text, "# Run report\n\n```text\n{}```", report.summary());
        if dropped > 0 {
            let _ = writeln!(
                text,
                "\n{dropped} samples were dropped on the way to the live viewer."
            );
        }
        let outcome = format!(
            "run ended: {} at {:.2} s",
            report.outcome.name(),
            report.sim_time_s
        );
        self.each(t, |rec| {
            rec.log(paths::REPORT, &TextDocument::from_markdown(text.as_str()))?;
            rec.log(
                paths::EVENTS,
                &TextLog::new(outcome.as_str()).with_level(TextLogLevel::INFO),
            )?;
            Ok(())
        })?;
        let live = self.live.is_some();
        let rows = self.logged_rows;
        let path = self.save.clone();
        self.close()?;
        self.report_live();
        if !self.quiet {
            if let Some(p) = &path {
                let size = std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
                (self.notice)(&format!(
                    "recording: {} ({:.2} MB, {rows} samples at {} Hz over {:.2} s)",
                    p.display(),
                    size as f64 / 1e6,
                    self.log_rate_hz,
                    report.sim_time_s
                ));
            }
        }
        if live {
            let st = &self.live_stats;
            let (msgs, lost) = (
                st.dropped_msgs.load(Ordering::Relaxed),
                st.lost_msgs.load(Ordering::Relaxed),
            );
            let rows_dropped = st.dropped_rows.load(Ordering::Relaxed);
            if dropped > 0 || msgs > 0 || lost > 0 || !self.quiet {
                let mut line = format!("live viewer: {dropped} samples dropped before logging");
                let _ = write!(
                    line,
                    ", {msgs} chunks ({rows_dropped} rows) dropped because the viewer fell behind"
                );
                if lost > 0 || st.gone.load(Ordering::Relaxed) {
                    let _ = write!(line, ", {lost} chunks not sent after the viewer went away");
                }
                (self.notice)(&line);
            }
        }
        Ok(())
    }
}

impl Drop for RerunSink {
    fn drop(&mut self) {
        if self.file.is_some() || self.live.is_some() {
            // A panic, a sink error, or a failed finish: keep what we have
            // and finish the file.
            if let Some(s) = self.unlogged.take() {
                let _ = self.log_row(&s);
            }
            let _ = self.close();
        }
    }
}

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
            let msgs = blueprint(&m, window).unwrap();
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
