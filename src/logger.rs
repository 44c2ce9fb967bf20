//! The Rerun logger: a [`Sink`] that turns the simulation's samples into a
//! Rerun recording, written to an `.rrd` file (`--save`), streamed to a
//! viewer (`--spawn`, `--connect`) or served to a browser (`--serve`), in any
//! combination.
//!
//! # Threads, batching and losses
//!
//! The sink runs on the runner's sink thread (see [`crate::run`]). It keeps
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

use crate::mission::{Mission, Phase};
use crate::run::Sink;
use crate::sim::{Report, StepOutput};
use crate::telemetry::{Event, EventKind, Mode, Sample};
use anyhow::{anyhow, bail, Context, Result};
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_sdk_types::blueprint::archetypes as bpa;
use rerun::external::re_sdk_types::blueprint::components as bpc;
use rerun::external::re_uri;
use rerun::sink::{GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};
use rerun::{
    Arrows3D, AsComponents, Asset3D, Color, LineStrips3D, Mesh3D, Points3D, Quaternion,
    RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines, StateChange, StateConfiguration,
    TextDocument, TextLog, TextLogLevel, TimeColumn, Transform3D, ViewCoordinates,
};
use std::fmt::Write as _;
use std::net::{TcpListener, TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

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

/// The geometry of the 3D model (assets/make_model.py), body axes (FRD), m.
mod model {
    pub const VSKYE_GLB: &[u8] = include_bytes!("../assets/vskye.glb");
    pub const ROTOR_GLB: &[u8] = include_bytes!("../assets/rotor.glb");
    /// Propeller plane in rotor axes (behind the hub).
    pub const PROP_X: f32 = -0.045;
    /// Propeller radius: 8 in diameter.
    pub const PROP_R: f32 = 0.1016;
}

/// Entity paths of the recording.
pub mod paths {
    /// NED world frame (`ViewCoordinates` FRD: x north, y east, z down).
    pub const WORLD: &str = "world";
    /// The ground plane z = 0.
    pub const GROUND: &str = "world/ground";
    /// The take-off point (the NED origin of the initial position, on the ground).
    pub const TAKEOFF: &str = "world/takeoff";
    /// Waypoints and setpoint steps of the mission phases.
    pub const WAYPOINTS: &str = "world/mission/waypoints";
    /// Acceptance radii of the waypoints (horizontal rings).
    pub const ACCEPTANCE: &str = "world/mission/acceptance";
    /// The planned path through the waypoints.
    pub const PLANNED_PATH: &str = "world/mission/planned_path";
    /// The current position reference (`Sample.refs.p_ned`).
    pub const SETPOINT: &str = "world/setpoint";
    /// The flown trajectory: `world/trajectory/<mode>/<segment>`.
    pub const TRAJECTORY: &str = "world/trajectory";
    /// A vertical line from the aircraft down to the ground (updated with the trajectory).
    pub const ALTITUDE_LINE: &str = "world/altitude_line";
    /// The aircraft: body frame (FRD, origin at the CG) in NED.
    pub const AIRCRAFT: &str = "world/aircraft";
    /// The airframe mesh.
    pub const MODEL: &str = "world/aircraft/model";
    /// Invisible points around the CG that the 3D view's eye tracks.
    pub const CAMERA_TARGET: &str = "world/aircraft/camera_target";
    /// Body axes (hidden in the default layout; toggle them in the blueprint panel).
    pub const BODY_AXES: &str = "world/aircraft/body_axes";
    /// Rotor hubs (static translation in body axes).
    pub const HUB_R: &str = "world/aircraft/rotor_r";
    pub const HUB_L: &str = "world/aircraft/rotor_l";
    /// Rotor frames: body axes rotated about y_B by the tilt λ, at the hubs;
    /// children: `model`, `disc`, `disc_rim`, `thrust` (arrow, N).
    pub const ROTOR_R: &str = "world/aircraft/rotor_r/frame";
    pub const ROTOR_L: &str = "world/aircraft/rotor_l/frame";
    /// Flight-mode and phase lanes.
    pub const MODE: &str = "modes/flight_mode";
    pub const PHASE: &str = "modes/phase";
    /// Event log.
    pub const EVENTS: &str = "events";
    /// Mission description (static) and the final report.
    pub const MISSION: &str = "mission";
    pub const REPORT: &str = "report";
}

/// A live destination.
#[derive(Debug, Clone, PartialEq)]
pub enum LiveTarget {
    /// Start a local viewer (or use the one already listening on `port`).
    Spawn { port: u16 },
    /// A running viewer or gRPC proxy.
    Connect { url: String },
    /// Host a gRPC server and the web viewer.
    Serve {
        bind: String,
        grpc_port: u16,
        web_port: u16,
    },
}

/// What the logger writes where.
#[derive(Debug, Clone)]
pub struct RerunConfig {
    pub save: Option<PathBuf>,
    pub live: Vec<LiveTarget>,
    /// Samples per simulated second (≤ the control rate).
    pub log_rate_hz: f64,
    /// Don't print the end-of-run lines.
    pub quiet: bool,
    /// Plots of the live viewers show this many seconds before the time
    /// cursor (an oscilloscope for real-time flights); `None`: the whole flight.
    pub live_plot_window_s: Option<f64>,
}

/// Whether an executable named `rerun` is on PATH.
pub fn rerun_on_path() -> bool {
    let Some(path) = std::env::var_os("PATH") else {
        return false;
    };
    std::env::split_paths(&path).any(|dir| {
        let p = dir.join("rerun");
        std::fs::metadata(&p).map(|m| m.is_file()).unwrap_or(false)
    })
}

/// A served web viewer, kept alive after the flight.
pub struct Serving {
    /// Open this in a browser.
    pub viewer_url: String,
    rec: Option<RecordingStream>,
}

impl Serving {
    /// Keeps serving until `stop` is set (Ctrl-C).
    pub fn wait(mut self, stop: &AtomicBool) {
        while !stop.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(100));
        }
        if let Some(rec) = self.rec.take() {
            let _ = rec.flush_with_timeout(Duration::from_secs(2));
        }
    }
}

/// A logger ready to fly, and the web viewer it serves (if `--serve`).
pub struct Opened {
    pub sink: RerunSink,
    pub serving: Option<Serving>,
    /// One line per destination, for the user.
    pub banner: Vec<String>,
}

// ---------------------------------------------------------------------------
// Live destinations: a bounded, lossy queue per viewer.

#[derive(Default)]
struct LiveStats {
    /// Chunks dropped because a viewer's queue was full.
    dropped_msgs: AtomicU64,
    /// Rows in them.
    dropped_rows: AtomicU64,
    /// Chunks not sent because the viewer had gone.
    lost_msgs: AtomicU64,
    gone: AtomicBool,
}

enum Inner {
    Grpc(GrpcSink),
    Other(Box<dyn LogSink>),
}

impl Inner {
    fn sink(&self) -> &dyn LogSink {
        match self {
            Inner::Grpc(g) => g,
            Inner::Other(s) => s.as_ref(),
        }
    }
    fn gone(&self) -> bool {
        matches!(self, Inner::Grpc(g) if matches!(g.status(), GrpcSinkConnectionState::Disconnected(_)))
    }
}

/// Feeds one viewer from a bounded queue on its own thread, so that a slow
/// or vanished viewer never blocks the logger.
struct Forwarder {
    tx: Mutex<Option<crossbeam_channel::Sender<LogMsg>>>,
    pending: Arc<AtomicUsize>,
    stats: Arc<LiveStats>,
    inner: Arc<Inner>,
    done: crossbeam_channel::Receiver<()>,
}

fn rows_of(msg: &LogMsg) -> u64 {
    match msg {
        LogMsg::ArrowMsg(_, m) => m.batch.num_rows() as u64,
        _ => 0,
    }
}

impl Forwarder {
    fn new(inner: Inner, stats: Arc<LiveStats>) -> Self {
        let (tx, rx) = crossbeam_channel::bounded::<LogMsg>(LIVE_QUEUE);
        let (done_tx, done) = crossbeam_channel::bounded::<()>(0);
        let inner = Arc::new(inner);
        let pending = Arc::new(AtomicUsize::new(0));
        {
            let (inner, pending, stats) = (inner.clone(), pending.clone(), stats.clone());
            std::thread::Builder::new()
                .name("rerun-live".into())
                .spawn(move || {
                    for msg in rx {
                        if stats.gone.load(Ordering::Relaxed) {
                            stats.lost_msgs.fetch_add(1, Ordering::Relaxed);
                        } else {
                            inner.sink().send(msg);
                            if inner.gone() {
                                stats.gone.store(true, Ordering::Relaxed);
                            }
                        }
                        pending.fetch_sub(1, Ordering::SeqCst);
                    }
                    drop(done_tx);
                })
                .expect("spawning the viewer thread");
        }
        Self {
            tx: Mutex::new(Some(tx)),
            pending,
            stats,
            inner,
            done,
        }
    }
}

impl LogSink for Forwarder {
    fn send(&self, msg: LogMsg) {
        if self.stats.gone.load(Ordering::Relaxed) {
            self.stats.lost_msgs.fetch_add(1, Ordering::Relaxed);
            return;
        }
        let guard = self.tx.lock().unwrap_or_else(|e| e.into_inner());
        let Some(tx) = guard.as_ref() else { return };
        self.pending.fetch_add(1, Ordering::SeqCst);
        match tx.try_send(msg) {
            Ok(()) => {}
            Err(e) => {
                self.pending.fetch_sub(1, Ordering::SeqCst);
                let msg = e.into_inner();
                self.stats.dropped_msgs.fetch_add(1, Ordering::Relaxed);
                self.stats
                    .dropped_rows
                    .fetch_add(rows_of(&msg), Ordering::Relaxed);
            }
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        // Never wait long on a viewer, whatever the caller asks.
        let timeout = timeout.min(Duration::from_secs(10));
        let start = Instant::now();
        while self.pending.load(Ordering::SeqCst) > 0 {
            if self.stats.gone.load(Ordering::Relaxed) {
                return Err(SinkFlushError::failed("the viewer went away"));
            }
            if start.elapsed() > timeout {
                return Err(SinkFlushError::Timeout);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        self.inner.sink().flush_blocking(
            timeout
                .saturating_sub(start.elapsed())
                .max(Duration::from_millis(100)),
        )
    }

    fn default_batcher_config(&self) -> rerun::log::ChunkBatcherConfig {
        rerun::log::ChunkBatcherConfig::LOW_LATENCY
    }
}

impl Drop for Forwarder {
    fn drop(&mut self) {
        // Close the queue and give the thread a moment to drain it; a viewer
        // that does not read is left behind (the process is ending).
        self.tx.lock().unwrap_or_else(|e| e.into_inner()).take();
        let _ = self.done.recv_timeout(Duration::from_secs(5));
    }
}

fn probe(addr: &str, what: &str) -> Result<()> {
    let addrs: Vec<_> = addr
        .to_socket_addrs()
        .with_context(|| format!("{what}: cannot resolve {addr}"))?
        .collect();
    let mut last = None;
    for a in &addrs {
        match TcpStream::connect_timeout(a, Duration::from_secs(2)) {
            Ok(_) => return Ok(()),
            Err(e) => last = Some(e),
        }
    }
    Err(anyhow!(
        "{}",
        last.map_or("no address".to_string(), |e| e.to_string())
    ))
}

/// Whether a child process has exited (Linux: it is gone or a zombie).
fn exited(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the command name in parentheses.
        Ok(stat) => stat
            .rsplit(')')
            .next()
            .is_some_and(|rest| rest.trim_start().starts_with('Z')),
        Err(_) => Path::new("/proc/self").exists(),
    }
}

fn port_open(port: u16) -> bool {
    TcpStream::connect_timeout(&([127, 0, 0, 1], port).into(), Duration::from_millis(500)).is_ok()
}

fn open_live(
    target: &LiveTarget,
    stats: &Arc<LiveStats>,
    banner: &mut Vec<String>,
) -> Result<(Forwarder, Option<String>)> {
    match target {
        LiveTarget::Connect { url } => {
            let uri: re_uri::ProxyUri = url.parse().map_err(|e| {
                anyhow!("--connect: `{url}` is not a Rerun gRPC URL ({e}); expected e.g. {DEFAULT_CONNECT_URL}")
            })?;
            let addr = format!("{}:{}", uri.origin.host, uri.origin.port);
            probe(&addr, "--connect").map_err(|e| {
                anyhow!(
                    "cannot reach a Rerun viewer at {url}: {e}.\n  Start one with `rerun` (install it with \
                     `{INSTALL_HINT}`), or use --spawn to start one, --serve for a browser, or --save FILE.rrd"
                )
            })?;
            banner.push(format!("streaming to the viewer at {url}"));
            Ok((
                Forwarder::new(Inner::Grpc(GrpcSink::new(uri)), stats.clone()),
                None,
            ))
        }
        LiveTarget::Spawn { port } => {
            let port = *port;
            if port_open(port) {
                banner.push(format!(
                    "streaming to the Rerun viewer already listening on port {port}"
                ));
            } else {
                let opts = rerun::SpawnOptions {
                    port,
                    hide_welcome_screen: true,
                    ..Default::default()
                };
                let info = rerun::spawn(&opts).map_err(|e| match e {
                    rerun::SpawnError::ExecutableNotFoundInPath { .. }
                    | rerun::SpawnError::ExecutableNotFound { .. } => anyhow!(
                        "--spawn: cannot start the Rerun viewer: no `rerun` executable on PATH.\n  \
                         Install it with `{INSTALL_HINT}`, or use --save FILE.rrd / --serve"
                    ),
                    e => anyhow!(
                        "--spawn: cannot start the Rerun viewer: {e}.\n  Install it with `{INSTALL_HINT}`"
                    ),
                })?;
                let start = Instant::now();
                while !port_open(port) {
                    let exited = info.child_pid.is_some_and(exited);
                    if exited || start.elapsed() > Duration::from_secs(20) {
                        bail!(
                            "--spawn: started `rerun`, but it {} (no display? use --serve to view \
                             in a browser, or --save FILE.rrd).\n  Is it the right version? `{INSTALL_HINT}`",
                            if exited {
                                "exited at once (its message is above)".to_string()
                            } else {
                                format!("did not open port {port} within 20 s")
                            }
                        );
                    }
                    std::thread::sleep(Duration::from_millis(100));
                }
                banner.push(format!("started the Rerun viewer (port {port})"));
            }
            let uri: re_uri::ProxyUri = format!("rerun+http://127.0.0.1:{port}/proxy")
                .parse()
                .map_err(|e| anyhow!("{e}"))?;
            Ok((
                Forwarder::new(Inner::Grpc(GrpcSink::new(uri)), stats.clone()),
                None,
            ))
        }
        LiveTarget::Serve {
            bind,
            grpc_port,
            web_port,
        } => {
            for (port, flag) in [(*grpc_port, "--grpc-port"), (*web_port, "--web-port")] {
                TcpListener::bind((bind.as_str(), port)).map_err(|e| {
                    anyhow!("--serve: cannot listen on {bind}:{port}: {e} (another viewer running? choose another {flag})")
                })?;
            }
            let options = rerun::ServerOptions {
                memory_limit: rerun::MemoryLimit::from_fraction_of_total(0.25),
                ..Default::default()
            };
            let sink = rerun::web_viewer::new_sink(
                false,
                bind,
                (*web_port).into(),
                None,
                *grpc_port,
                options,
            )
            .map_err(|e| anyhow!("--serve: {e}"))?;
            let host = if bind == "0.0.0.0" || bind == "::" {
                "localhost"
            } else {
                bind.as_str()
            };
            let url =
                format!("http://{host}:{web_port}/?url=rerun%2Bhttp://{host}:{grpc_port}/proxy");
            banner.push(format!("serving the web viewer: open {url}"));
            banner.push(format!(
                "  (native viewer: rerun --connect rerun+http://{host}:{grpc_port}/proxy)"
            ));
            Ok((Forwarder::new(Inner::Other(sink), stats.clone()), Some(url)))
        }
    }
}

// ---------------------------------------------------------------------------
// Colours and the plots.

fn rgb(r: u8, g: u8, b: u8) -> Color {
    Color::from_rgb(r, g, b)
}

/// Colour of a flight mode (trajectory, mode lane).
pub fn mode_color(mode: Mode) -> Color {
    #[allow(unreachable_patterns)]
    match mode {
        Mode::Ground => rgb(150, 150, 150),
        Mode::Takeoff => rgb(255, 205, 50),
        Mode::Vtol => rgb(70, 165, 255),
        Mode::Transition => rgb(255, 130, 40),
        Mode::FixedWing => rgb(60, 215, 100),
        Mode::BackTransition => rgb(225, 90, 225),
        Mode::Landing => rgb(175, 140, 255),
        Mode::OpenLoop => rgb(235, 235, 235),
        Mode::Crashed => rgb(255, 40, 40),
        // Modes added later get a colour from a fixed palette.
        other => {
            const PALETTE: [(u8, u8, u8); 4] = [
                (0, 200, 200),
                (200, 200, 0),
                (200, 100, 100),
                (100, 200, 150),
            ];
            let i = Mode::ALL.iter().position(|m| *m == other).unwrap_or(0) % PALETTE.len();
            rgb(PALETTE[i].0, PALETTE[i].1, PALETTE[i].2)
        }
    }
}

const MEAS: (u8, u8, u8) = (80, 170, 255);
const REF: (u8, u8, u8) = (255, 165, 60);
const RIGHT: (u8, u8, u8) = (60, 205, 95);
const LEFT: (u8, u8, u8) = (245, 85, 85);
const RIGHT_ACT: (u8, u8, u8) = (150, 235, 170);
const LEFT_ACT: (u8, u8, u8) = (250, 170, 170);

/// Thrust toward the tail (δ < 0, VTOL sense: the rotors pull).
const PULL: (u8, u8, u8) = (255, 150, 30);
/// Thrust toward the nose (δ > 0, fixed-wing sense: the rotors push).
const PUSH: (u8, u8, u8) = (40, 200, 255);

/// One plot: an entity of `Scalars` whose instances are the series.
struct PlotDef {
    path: &'static str,
    title: &'static str,
    series: &'static [(&'static str, (u8, u8, u8))],
    /// Series shown by default (others hidden, toggle them in the legend).
    hidden_from: usize,
}

const fn p(
    path: &'static str,
    title: &'static str,
    series: &'static [(&'static str, (u8, u8, u8))],
) -> PlotDef {
    PlotDef {
        path,
        title,
        series,
        hidden_from: usize::MAX,
    }
}

mod ix {
    pub const POS_NE: usize = 0;
    pub const ALT: usize = 1;
    pub const VZ: usize = 2;
    pub const ATT_V: usize = 3;
    pub const HEADING: usize = 4;
    pub const RATE_P: usize = 5;
    pub const ROLL_PITCH: usize = 6;
    pub const YAW: usize = 7;
    pub const AIRSPEED: usize = 8;
    pub const THROTTLE: usize = 9;
    pub const TILT: usize = 10;
    pub const THRUST: usize = 11;
    pub const ALPHA: usize = 12;
    pub const FORCES: usize = 13;
}

const X_C: (u8, u8, u8) = (80, 170, 255);
const Y_C: (u8, u8, u8) = (120, 225, 120);
const X_REF: (u8, u8, u8) = (255, 165, 60);
const Y_REF: (u8, u8, u8) = (240, 110, 200);

/// Measured series come first and references after, so that a row without
/// references (no controller) keeps every series at its instance index.
const PLOTS: &[PlotDef] = &[
    p(
        "plots/vtol/position",
        "x north, y east (m)",
        &[
            ("x (m)", X_C),
            ("y (m)", Y_C),
            ("x ref (m)", X_REF),
            ("y ref (m)", Y_REF),
        ],
    ),
    p(
        "plots/vtol/altitude",
        "altitude h = −z (m)",
        &[("h (m)", MEAS), ("h ref (m)", REF)],
    ),
    p(
        "plots/vtol/vz",
        "vertical speed v_z, down + (m/s)",
        &[("v_z (m/s)", MEAS), ("v_z ref (m/s)", REF)],
    ),
    p(
        "plots/vtol/attitude",
        "vertical Euler θ_v, ψ_v (deg)",
        &[
            ("θ_v (deg)", X_C),
            ("ψ_v (deg)", Y_C),
            ("θ_v ref (deg)", X_REF),
            ("ψ_v ref (deg)", Y_REF),
        ],
    ),
    p(
        "plots/vtol/heading",
        "heading φ_v (deg)",
        &[("φ_v (deg)", MEAS), ("φ_v ref (deg)", REF)],
    ),
    p(
        "plots/vtol/rate_p",
        "heading rate p (deg/s)",
        &[("p (deg/s)", MEAS), ("p ref (deg/s)", REF)],
    ),
    p(
        "plots/fixed_wing/roll_pitch",
        "3-2-1 Euler: roll φ, pitch θ (deg)",
        &[
            ("roll (deg)", X_C),
            ("pitch (deg)", Y_C),
            ("roll ref (deg)", X_REF),
            ("pitch ref (deg)", Y_REF),
        ],
    ),
    p(
        "plots/fixed_wing/yaw",
        "3-2-1 Euler: yaw ψ (deg)",
        &[("yaw (deg)", MEAS), ("yaw ref (deg)", REF)],
    ),
    p(
        "plots/airspeed",
        "airspeed V (m/s)",
        &[("V (m/s)", MEAS), ("V ref (m/s)", REF)],
    ),
    // Commanded; the throttle reached shows in the thrust plot (T = k_T δ).
    p(
        "plots/actuators/throttle",
        "throttle δ commanded (−1…1; < 0: thrust to the tail)",
        &[("δ_R", RIGHT), ("δ_L", LEFT)],
    ),
    PlotDef {
        path: "plots/actuators/tilt",
        title: "tilt λ (deg)",
        series: &[
            ("λ_R (deg)", RIGHT),
            ("λ_L (deg)", LEFT),
            ("λ_R actual (deg)", RIGHT_ACT),
            ("λ_L actual (deg)", LEFT_ACT),
        ],
        hidden_from: 2,
    },
    p(
        "plots/actuators/thrust",
        "thrust along the rotor axis (N)",
        &[("T_R (N)", RIGHT), ("T_L (N)", LEFT)],
    ),
    p(
        "plots/aero/alpha_beta",
        "angle of attack α, sideslip β (deg)",
        &[("α (deg)", MEAS), ("β (deg)", (190, 130, 255))],
    ),
    p(
        "plots/aero/forces",
        "lift L, drag D (N)",
        &[("L (N)", MEAS), ("D (N)", (255, 110, 80))],
    ),
];

/// Whether a controller is flying (references exist).
fn controlled(s: &Sample) -> bool {
    let r = &s.refs;
    r.vz.is_some()
        || r.heading.is_some()
        || r.theta_v.is_some()
        || r.roll.is_some()
        || r.pitch.is_some()
        || r.airspeed.is_some()
}

#[derive(Default)]
struct ScalarBuf {
    values: Vec<f64>,
    lengths: Vec<usize>,
}

impl ScalarBuf {
    fn push(&mut self, v: &[f64]) {
        // Plots need no more than single precision; the zeroed low bits
        // make the file compress better (the CSV keeps full precision).
        self.values.extend(v.iter().map(|x| *x as f32 as f64));
        self.lengths.push(v.len());
    }
    /// Measured value and, when it exists, its reference.
    fn push2(&mut self, meas: f64, reference: Option<f64>) {
        match reference {
            Some(r) => self.push(&[meas, r]),
            None => self.push(&[meas]),
        }
    }
    /// Two measured values and their references (NaN for a missing one).
    fn push4(&mut self, a: f64, b: f64, ra: Option<f64>, rb: Option<f64>) {
        match (ra, rb) {
            (None, None) => self.push(&[a, b]),
            (Some(ra), None) => self.push(&[a, b, ra]),
            (ra, Some(rb)) => self.push(&[a, b, ra.unwrap_or(f64::NAN), rb]),
        }
    }
    fn clear(&mut self) {
        self.values.clear();
        self.lengths.clear();
    }
}

fn push_plots(bufs: &mut [ScalarBuf], s: &Sample) {
    let deg = f64::to_degrees;
    let r = &s.refs;
    let pos = r.p_ned;
    let ctl = controlled(s).then_some(());
    let st = &s.state;
    bufs[ix::POS_NE].push4(
        st.p_ned.x,
        st.p_ned.y,
        ctl.map(|_| pos.x),
        ctl.map(|_| pos.y),
    );
    bufs[ix::ALT].push2(-st.p_ned.z, ctl.map(|_| -pos.z));
    bufs[ix::VZ].push2(s.v_ned.z, r.vz);
    bufs[ix::ATT_V].push4(
        deg(s.vertical.theta_v),
        deg(s.vertical.psi_v),
        r.theta_v.map(deg),
        r.psi_v.map(deg),
    );
    bufs[ix::HEADING].push2(deg(s.vertical.phi_v), r.heading.map(deg));
    bufs[ix::RATE_P].push2(deg(st.w_body.x), r.rate_p.map(deg));
    bufs[ix::ROLL_PITCH].push4(
        deg(s.euler.roll),
        deg(s.euler.pitch),
        r.roll.map(deg),
        r.pitch.map(deg),
    );
    bufs[ix::YAW].push2(deg(s.euler.yaw), r.yaw.map(deg));
    bufs[ix::AIRSPEED].push2(s.airspeed, r.airspeed);
    bufs[ix::THROTTLE].push(&[s.cmd.delta_r, s.cmd.delta_l]);
    bufs[ix::TILT].push(&[
        deg(s.cmd.lambda_r),
        deg(s.cmd.lambda_l),
        deg(s.actual.lambda_r),
        deg(s.actual.lambda_l),
    ]);
    let (tr, tl) = axial_thrust(s);
    bufs[ix::THRUST].push(&[tr, tl]);
    bufs[ix::ALPHA].push(&[deg(s.alpha), deg(s.beta)]);
    bufs[ix::FORCES].push(&[s.lift_n, s.drag_n]);
}

/// Signed thrust along each rotor axis (N): < 0 toward the tail.
fn axial_thrust(s: &Sample) -> (f64, f64) {
    let axis = |l: f64| nalgebra::Vector3::new(l.cos(), 0.0, -l.sin());
    (
        s.thrust_r_body.dot(&axis(s.actual.lambda_r)),
        s.thrust_l_body.dot(&axis(s.actual.lambda_l)),
    )
}

fn quat_about_y(angle: f64) -> Quaternion {
    let h = 0.5 * angle;
    Quaternion::from_xyzw([0.0, h.sin() as f32, 0.0, h.cos() as f32])
}

fn f3(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

// ---------------------------------------------------------------------------
// Column buffers, one per destination.

#[derive(Default)]
struct Rows {
    t: Vec<f64>,
    pos: Vec<[f32; 3]>,
    quat: Vec<Quaternion>,
    rotor_q: [Vec<Quaternion>; 2],
    thrust_vec: [Vec<[f32; 3]>; 2],
    /// The setpoint only when it moves (the viewer holds the last value).
    setpoint_t: Vec<f64>,
    setpoint: Vec<[f32; 3]>,
    setpoint_len: Vec<usize>,
    plots: Vec<ScalarBuf>,
}

/// What changes rarely is logged only when it changes.
#[derive(Default)]
struct Held {
    setpoint: Option<Option<[f32; 3]>>,
    pull: [Option<bool>; 2],
}

impl Rows {
    fn new() -> Self {
        Self {
            plots: PLOTS.iter().map(|_| ScalarBuf::default()).collect(),
            ..Default::default()
        }
    }

    fn len(&self) -> usize {
        self.t.len()
    }

    fn push(&mut self, s: &Sample, setpoint: Option<Option<[f32; 3]>>) {
        self.t.push(s.t);
        self.pos.push(f3(&s.state.p_ned));
        let q = &s.state.q;
        self.quat.push(Quaternion::from_xyzw([
            q.i as f32, q.j as f32, q.k as f32, q.w as f32,
        ]));
        let (tr, tl) = axial_thrust(s);
        for (i, (lambda, thrust)) in [(s.actual.lambda_r, tr), (s.actual.lambda_l, tl)]
            .into_iter()
            .enumerate()
        {
            self.rotor_q[i].push(quat_about_y(lambda));
            // The arrow starts at the propeller and shows the thrust on the aircraft.
            self.thrust_vec[i].push([thrust as f32 * THRUST_M_PER_N, 0.0, 0.0]);
        }
        if let Some(sp) = setpoint {
            self.setpoint_t.push(s.t);
            match sp {
                Some(p) => {
                    self.setpoint.push(p);
                    self.setpoint_len.push(1);
                }
                None => self.setpoint_len.push(0),
            }
        }
        push_plots(&mut self.plots, s);
    }

    /// Sends the buffered rows as columns and empties the buffers.
    fn send(&mut self, rec: &RecordingStream) -> Result<()> {
        if self.t.is_empty() {
            return Ok(());
        }
        let time = || TimeColumn::new_duration_secs(TIMELINE, self.t.iter().copied());
        rec.send_columns(
            paths::AIRCRAFT,
            [time()],
            Transform3D::update_fields()
                .with_many_translation(self.pos.drain(..))
                .with_many_quaternion(self.quat.drain(..))
                .columns_of_unit_batches()?,
        )?;
        for (i, path) in [paths::ROTOR_R, paths::ROTOR_L].into_iter().enumerate() {
            rec.send_columns(
                path,
                [time()],
                Transform3D::update_fields()
                    .with_many_quaternion(self.rotor_q[i].drain(..))
                    .columns_of_unit_batches()?,
            )?;
            rec.send_columns(
                format!("{path}/thrust"),
                [time()],
                Arrows3D::update_fields()
                    .with_vectors(self.thrust_vec[i].drain(..))
                    .columns_of_unit_batches()?,
            )?;
        }
        if !self.setpoint_t.is_empty() {
            rec.send_columns(
                paths::SETPOINT,
                [TimeColumn::new_duration_secs(
                    TIMELINE,
                    self.setpoint_t.drain(..),
                )],
                Points3D::update_fields()
                    .with_positions(self.setpoint.drain(..))
                    .columns(std::mem::take(&mut self.setpoint_len))?,
            )?;
        }
        for (def, buf) in PLOTS.iter().zip(self.plots.iter_mut()) {
            rec.send_columns(
                def.path,
                [time()],
                Scalars::new(buf.values.drain(..)).columns(std::mem::take(&mut buf.lengths))?,
            )?;
            buf.clear();
        }
        self.t.clear();
        Ok(())
    }
}

struct Dest {
    rec: RecordingStream,
    rows: Rows,
    max_rows: usize,
    max_wall: Duration,
    last_flush: Instant,
}

impl Dest {
    fn new(rec: RecordingStream, max_rows: usize, max_wall: Duration) -> Self {
        Self {
            rec,
            rows: Rows::new(),
            max_rows,
            max_wall,
            last_flush: Instant::now(),
        }
    }
    fn flush(&mut self) -> Result<()> {
        self.last_flush = Instant::now();
        self.rows.send(&self.rec)
    }
    fn maybe_flush(&mut self) -> Result<()> {
        if self.rows.len() >= self.max_rows
            || (self.rows.len() > 0 && self.last_flush.elapsed() >= self.max_wall)
        {
            self.flush()?;
        }
        Ok(())
    }
}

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
        let (level, color) = match &e.kind {
            EventKind::Crash { .. } => (TextLogLevel::CRITICAL, Some(rgb(255, 60, 60))),
            EventKind::ModeChange { to, .. } => (TextLogLevel::INFO, Some(mode_color(*to))),
            EventKind::Touchdown { .. } | EventKind::LiftOff => {
                (TextLogLevel::INFO, Some(rgb(255, 205, 50)))
            }
            EventKind::PhaseStart { .. } | EventKind::WaypointReached { .. } => {
                (TextLogLevel::INFO, None)
            }
            EventKind::SetpointChange { .. } => (TextLogLevel::DEBUG, None),
            EventKind::Info { message }
                if message.contains("timed out") || message.contains("cap") =>
            {
                (TextLogLevel::WARN, None)
            }
            EventKind::Info { .. } => (TextLogLevel::INFO, None),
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
            eprintln!(
                "warning: the live viewer ({}) went away at t = {:.2} s; the flight goes on{}",
                self.live_names.join(", "),
                self.last_t,
                if self.file.is_some() {
                    " and the recording file is still written"
                } else {
                    ""
                }
            );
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
            d.rec
                .flush_blocking()
                .map_err(|e| anyhow!("{e}"))
                .with_context(|| self.save_name())?;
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

    fn sample(&mut self, out: &StepOutput) -> Result<()> {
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

    fn finish(&mut self, report: &Report, dropped: u64) -> Result<()> {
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
                eprintln!(
                    "recording: {} ({:.2} MB, {rows} samples at {} Hz over {:.2} s)",
                    p.display(),
                    size as f64 / 1e6,
                    self.log_rate_hz,
                    report.sim_time_s
                );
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
                eprintln!("{line}");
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

// ---------------------------------------------------------------------------
// Opening: streams, the static scene, the blueprint.

fn new_recording_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("{}-{:x}-{:x}", APP_ID, nanos, std::process::id())
}

/// Opens the destinations, logs the static scene and the layout.
pub fn open(cfg: &RerunConfig, mission: &Mission) -> Result<Opened> {
    let control_rate = 1.0 / mission.timing.control_period_s;
    if !(cfg.log_rate_hz.is_finite()
        && cfg.log_rate_hz > 0.0
        && cfg.log_rate_hz <= control_rate * (1.0 + 1e-9))
    {
        bail!(
            "--log-rate must be in (0, {control_rate}] Hz (the control rate of this mission), got {}",
            cfg.log_rate_hz
        );
    }
    let id = new_recording_id();
    let name = mission.name.clone();
    let builder = || {
        RecordingStreamBuilder::new(APP_ID)
            .recording_id(id.clone())
            .recording_name(name.clone())
    };
    let mut banner = Vec::new();

    // Check the file can be written before starting a viewer; create it
    // once the viewers are up (a viewer error leaves no stray file).
    if let Some(path) = &cfg.save {
        check_writable(path)?;
    }
    let stats = Arc::new(LiveStats::default());
    let mut serving_url = None;
    let live = if cfg.live.is_empty() {
        None
    } else {
        let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
        for target in &cfg.live {
            let (fw, url) = open_live(target, &stats, &mut banner)?;
            if url.is_some() {
                serving_url = url;
            }
            sinks.push(Box::new(fw));
        }
        let sink: Box<dyn LogSink> = if sinks.len() == 1 {
            sinks.pop().expect("one")
        } else {
            Box::new(rerun::sink::MultiSink::new(sinks))
        };
        let (_, store_info, props, batcher, hooks, _) = builder().into_args();
        let rec = RecordingStream::new(store_info, props, batcher, hooks, sink)?;
        Some(Dest::new(rec, usize::MAX, LIVE_FLUSH_WALL))
    };

    let file = match &cfg.save {
        Some(path) => {
            let rec = builder()
                .save(path)
                .map_err(|e| anyhow!("--save: cannot create {}: {e}", path.display()))?;
            banner.push(format!("saving the recording to {}", path.display()));
            Some(Dest::new(rec, FILE_CHUNK_ROWS, FILE_FLUSH_WALL))
        }
        None => None,
    };

    for (d, window) in file
        .iter()
        .map(|d| (d, None))
        .chain(live.iter().map(|d| (d, cfg.live_plot_window_s)))
    {
        d.rec.set_log_tick_enabled(false);
        d.rec.set_log_time_enabled(false);
        log_static_scene(&d.rec, mission)?;
        send_blueprint(&d.rec, &blueprint(mission, window)?);
    }

    let serving = serving_url.map(|url| Serving {
        viewer_url: url,
        rec: live.as_ref().map(|d| d.rec.clone()),
    });
    let live_names = cfg
        .live
        .iter()
        .map(|t| match t {
            LiveTarget::Spawn { port } => format!("spawned, port {port}"),
            LiveTarget::Connect { url } => url.clone(),
            LiveTarget::Serve {
                bind, grpc_port, ..
            } => format!("served on {bind}:{grpc_port}"),
        })
        .collect();
    let sink = RerunSink {
        file,
        live,
        save: cfg.save.clone(),
        live_stats: stats,
        live_gone_reported: false,
        live_names,
        log_rate_hz: cfg.log_rate_hz,
        next_log_t: 0.0,
        logged_rows: 0,
        traj: Trajectory {
            index: 0,
            mode: None,
            points: Vec::new(),
            last_t: 0.0,
        },
        held: Held::default(),
        unlogged: None,
        mode: None,
        last_t: 0.0,
        quiet: cfg.quiet,
    };
    Ok(Opened {
        sink,
        serving,
        banner,
    })
}

fn check_writable(path: &Path) -> Result<()> {
    if path.is_dir() {
        bail!("--save: {} is a directory", path.display());
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            bail!("--save: the directory {} does not exist", dir.display());
        }
    }
    Ok(())
}

/// Waypoints (position, label, acceptance radius) and the planned path.
struct Plan {
    points: Vec<([f32; 3], String, f32)>,
    path: Vec<[f32; 3]>,
}

fn plan(m: &Mission) -> Plan {
    let mut cur = m.initial.state.p_ned;
    let mut plan = Plan {
        points: Vec::new(),
        path: vec![f3(&cur)],
    };
    let add = |plan: &mut Plan, p: nalgebra::Vector3<f64>, label: String, radius: f64| {
        plan.points.push((f3(&p), label, radius as f32));
        plan.path.push(f3(&p));
    };
    for (pi, ph) in m.phases.iter().enumerate() {
        match &ph.phase {
            Phase::Takeoff { altitude_m, .. } => {
                cur = nalgebra::Vector3::new(cur.x, cur.y, -altitude_m);
                add(
                    &mut plan,
                    cur,
                    format!("{pi}: take-off to {altitude_m} m"),
                    0.0,
                );
            }
            Phase::Setpoints { steps, .. } => {
                for st in steps {
                    let mut changed = false;
                    if let Some(p) = st.position_ned {
                        cur = nalgebra::Vector3::from(p);
                        changed = true;
                    }
                    if let Some(a) = st.altitude_m {
                        cur.z = -a;
                        changed = true;
                    }
                    if changed {
                        add(&mut plan, cur, format!("{pi}: t+{} s", st.t_s), 0.0);
                    }
                }
            }
            Phase::Vtol { waypoints, .. } | Phase::FixedWing { waypoints, .. } => {
                for (i, w) in waypoints.iter().enumerate() {
                    cur = w.p_ned;
                    add(
                        &mut plan,
                        cur,
                        format!("wp {pi}.{i}"),
                        w.acceptance_radius_m,
                    );
                }
            }
            Phase::Transition {
                toward_ned: Some(t),
                ..
            } => {
                cur = *t;
                add(&mut plan, cur, format!("{pi}: transition toward"), 0.0);
            }
            Phase::Transition { .. } | Phase::BackTransition => {}
            Phase::Land { .. } => {
                cur = nalgebra::Vector3::new(cur.x, cur.y, 0.0);
                add(&mut plan, cur, format!("{pi}: land"), 0.0);
            }
        }
    }
    plan
}

fn circle(center: [f32; 3], r: f32, n: usize) -> Vec<[f32; 3]> {
    (0..=n)
        .map(|k| {
            let a = std::f32::consts::TAU * k as f32 / n as f32;
            [center[0] + r * a.cos(), center[1] + r * a.sin(), center[2]]
        })
        .collect()
}

fn mission_markdown(m: &Mission) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Mission `{}`\n\n{}\n", m.name, m.description.trim());
    let _ = writeln!(s, "- source: `{}`", m.source);
    let _ = writeln!(s, "- gains: {}", m.gains.name());
    let p = m.initial.state.p_ned;
    let _ = writeln!(
        s,
        "- start: ({:.1}, {:.1}, {:.1}) m NED{}",
        p.x,
        p.y,
        p.z,
        if m.initial.on_ground {
            ", on the ground"
        } else {
            ""
        }
    );
    if let Some(d) = m.duration_s {
        let _ = writeln!(s, "- duration cap: {d} s");
    }
    let _ = writeln!(s, "\n## Phases\n");
    for (i, ph) in m.phases.iter().enumerate() {
        let _ = writeln!(s, "{i}. **{}** ({})", ph.name, ph.kind.name());
    }
    let _ = writeln!(
        s,
        "\n## Reading the 3D view\n\n- world: NED (x north, y east, z down), ground at z = 0\n\
         - trajectory colour = flight mode (see the mode lane)\n\
         - thrust arrows: {} m per N; orange = thrust toward the tail (δ < 0, VTOL), cyan = toward the nose (δ > 0)\n\
         - magenta point: the position setpoint; white points: waypoints\n\
         - body axes: `world/aircraft/body_axes` (hidden; show it in the blueprint panel)",
        THRUST_M_PER_N
    );
    s
}

fn log_static_scene(rec: &RecordingStream, m: &Mission) -> Result<()> {
    rec.log_static(paths::WORLD, &ViewCoordinates::FRD())?;

    // The ground: a large plane just below z = 0 (the grid of the 3D view is at z = 0).
    let g = 2000.0_f32;
    rec.log_static(
        paths::GROUND,
        &Mesh3D::new([[-g, -g, 0.02], [g, -g, 0.02], [g, g, 0.02], [-g, g, 0.02]])
            .with_triangle_indices([[0, 1, 2], [0, 2, 3]])
            .with_vertex_normals([[0.0, 0.0, -1.0]; 4])
            .with_albedo_factor(rgb(58, 74, 52).0),
    )?;
    let p0 = m.initial.state.p_ned;
    let pad = [p0.x as f32, p0.y as f32, -0.01];
    rec.log_static(
        format!("{}/pad", paths::TAKEOFF),
        &LineStrips3D::new([circle(pad, 1.0, 48), circle(pad, 0.6, 48)])
            .with_colors([rgb(255, 255, 255)])
            .with_radii([0.012_f32]),
    )?;
    rec.log_static(
        paths::TAKEOFF,
        &Points3D::new([pad])
            .with_radii([0.08_f32])
            .with_colors([rgb(255, 255, 255)])
            .with_labels(["take-off"]),
    )?;
    rec.log_static(
        format!("{}/north_east", paths::TAKEOFF),
        &Arrows3D::from_vectors([[3.0_f32, 0.0, 0.0], [0.0, 3.0, 0.0]])
            .with_origins([pad, pad])
            .with_colors([rgb(230, 80, 80), rgb(80, 200, 90)])
            .with_labels(["N", "E"])
            .with_radii([0.04_f32]),
    )?;

    // The mission plan.
    let plan = plan(m);
    if !plan.points.is_empty() {
        rec.log_static(
            paths::WAYPOINTS,
            &Points3D::new(plan.points.iter().map(|p| p.0))
                .with_radii([0.12_f32])
                .with_colors([rgb(245, 245, 245)])
                .with_labels(plan.points.iter().map(|p| p.1.clone())),
        )?;
        // Acceptance radii as horizontal rings at the waypoints' altitude
        // (spheres of 30 m in fixed wing would hide the aircraft).
        let rings: Vec<_> = plan
            .points
            .iter()
            .filter(|p| p.2 > 0.0)
            .map(|p| circle(p.0, p.2, 64))
            .collect();
        if !rings.is_empty() {
            rec.log_static(
                paths::ACCEPTANCE,
                &LineStrips3D::new(rings)
                    .with_colors([Color::from_unmultiplied_rgba(245, 245, 245, 120)])
                    .with_radii([0.012_f32]),
            )?;
        }
        // World-size radii: in screen points, Rerun sizes long lines by their
        // distance to the camera as a whole, and a path of kilometres near the
        // aircraft would be drawn metres wide.
        rec.log_static(
            paths::PLANNED_PATH,
            &LineStrips3D::new([plan.path.clone()])
                .with_colors([Color::from_unmultiplied_rgba(255, 255, 255, 110)])
                .with_radii([0.012_f32]),
        )?;
    }
    rec.log_static(
        paths::ALTITUDE_LINE,
        &LineStrips3D::update_fields()
            .with_colors([Color::from_unmultiplied_rgba(255, 255, 255, 70)])
            .with_radii([0.01_f32]),
    )?;
    rec.log_static(
        paths::SETPOINT,
        &Points3D::update_fields()
            .with_radii([0.1_f32])
            .with_colors([rgb(255, 60, 220)])
            .with_labels(["setpoint"])
            .with_show_labels(false),
    )?;

    // The aircraft: its model, body axes, rotor frames.
    let c = 1.9_f32;
    rec.log_static(
        paths::CAMERA_TARGET,
        &Points3D::new([[-c, -c, -c], [c, c, c]])
            .with_radii([0.0_f32])
            .with_colors([Color::from_unmultiplied_rgba(0, 0, 0, 0)]),
    )?;
    rec.log_static(
        paths::MODEL,
        &Asset3D::from_file_contents(model::VSKYE_GLB.to_vec(), Some(rerun::MediaType::glb())),
    )?;
    rec.log_static(
        paths::BODY_AXES,
        &Arrows3D::from_vectors([[0.6_f32, 0.0, 0.0], [0.0, 0.6, 0.0], [0.0, 0.0, 0.6]])
            .with_colors([rgb(230, 70, 70), rgb(70, 210, 90), rgb(80, 130, 255)])
            .with_labels(["x_B nose", "y_B right", "z_B belly"])
            .with_radii([0.008_f32]),
    )?;
    let (hub_r, hub_l) = crate::rotors::rotor_positions_body(&m.airframe);
    let disc_n = 40;
    let mut disc_v = vec![[model::PROP_X, 0.0, 0.0]];
    for k in 0..disc_n {
        let a = std::f32::consts::TAU * k as f32 / disc_n as f32;
        disc_v.push([
            model::PROP_X,
            model::PROP_R * a.cos(),
            model::PROP_R * a.sin(),
        ]);
    }
    let disc_i: Vec<[u32; 3]> = (0..disc_n as u32)
        .map(|k| [0, 1 + k, 1 + (k + 1) % disc_n as u32])
        .collect();
    for (hub_path, path, hub, label) in [
        (paths::HUB_R, paths::ROTOR_R, hub_r, "R"),
        (paths::HUB_L, paths::ROTOR_L, hub_l, "L"),
    ] {
        // The hub is a static translation; its child, the rotor frame, turns with the tilt.
        rec.log_static(hub_path, &Transform3D::from_translation(f3(&hub)))?;
        rec.log_static(
            format!("{path}/model"),
            &Asset3D::from_file_contents(model::ROTOR_GLB.to_vec(), Some(rerun::MediaType::glb())),
        )?;
        rec.log_static(
            format!("{path}/disc"),
            &Mesh3D::new(disc_v.clone())
                .with_triangle_indices(disc_i.clone())
                .with_albedo_factor(Color::from_unmultiplied_rgba(200, 200, 210, 60).0),
        )?;
        rec.log_static(
            format!("{path}/disc_rim"),
            &LineStrips3D::new([(0..=disc_n)
                .map(|k| {
                    let a = std::f32::consts::TAU * k as f32 / disc_n as f32;
                    [
                        model::PROP_X,
                        model::PROP_R * a.cos(),
                        model::PROP_R * a.sin(),
                    ]
                })
                .collect::<Vec<_>>()])
            .with_colors([rgb(220, 220, 230)])
            .with_radii([-1.0_f32]),
        )?;
        rec.log_static(
            format!("{path}/thrust"),
            &Arrows3D::update_fields()
                .with_origins([[model::PROP_X, 0.0, 0.0]])
                .with_radii([0.012_f32])
                .with_labels([format!("T_{label}")])
                .with_show_labels(false),
        )?;
    }

    // Mode lane: every mode, with the trajectory colours (generic over Mode::ALL).
    rec.log_static(
        paths::MODE,
        &StateConfiguration::new()
            .with_values(Mode::ALL.iter().map(|m| m.name()))
            .with_labels(Mode::ALL.iter().map(|m| m.name()))
            .with_colors(Mode::ALL.iter().map(|m| mode_color(*m))),
    )?;
    // Phase lane: the mission's phases, in a palette.
    const PHASE_COLORS: [(u8, u8, u8); 6] = [
        (150, 110, 210),
        (90, 160, 170),
        (200, 140, 90),
        (110, 170, 110),
        (190, 100, 140),
        (130, 140, 200),
    ];
    rec.log_static(
        paths::PHASE,
        &StateConfiguration::new()
            .with_values(m.phases.iter().map(|p| p.name.clone()))
            .with_labels(
                m.phases
                    .iter()
                    .enumerate()
                    .map(|(i, p)| format!("{i}: {}", p.name)),
            )
            .with_colors((0..m.phases.len()).map(|i| {
                let c = PHASE_COLORS[i % PHASE_COLORS.len()];
                rgb(c.0, c.1, c.2)
            })),
    )?;

    // Plot styles.
    for def in PLOTS {
        rec.log_static(
            def.path,
            &SeriesLines::new()
                .with_names(def.series.iter().map(|s| s.0))
                .with_colors(def.series.iter().map(|s| rgb(s.1 .0, s.1 .1, s.1 .2)))
                .with_widths(def.series.iter().map(|_| 1.5_f32))
                .with_visible_series(
                    def.series
                        .iter()
                        .enumerate()
                        .map(|(i, _)| i < def.hidden_from),
                ),
        )?;
    }
    rec.log_static(
        paths::MISSION,
        &TextDocument::from_markdown(mission_markdown(m)),
    )?;
    Ok(())
}

// ---------------------------------------------------------------------------
// The blueprint (default layout), written with the blueprint archetypes.

struct Node {
    path: String,
    id: [u8; 16],
}

fn uuid_str(b: &[u8; 16]) -> String {
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{}-{}-{}-{}-{}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

struct Bp {
    rec: RecordingStream,
    seed: u64,
    /// Time axis of the plots.
    time_range: rerun::datatypes::TimeRange,
}

impl Bp {
    fn id(&mut self, name: &str) -> [u8; 16] {
        // Deterministic per layout, distinct per node (FNV-1a).
        let mut out = [0u8; 16];
        for half in 0..2u64 {
            let mut h: u64 = 0xcbf29ce484222325 ^ self.seed.wrapping_mul(31).wrapping_add(half);
            for b in name.bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x100000001b3);
            }
            out[half as usize * 8..half as usize * 8 + 8].copy_from_slice(&h.to_be_bytes());
        }
        self.seed += 1;
        out[6] = (out[6] & 0x0f) | 0x40;
        out[8] = (out[8] & 0x3f) | 0x80;
        out
    }

    fn view(&mut self, class: &str, name: &str, origin: &str, contents: &[&str]) -> Result<Node> {
        let id = self.id(name);
        let path = format!("view/{}", uuid_str(&id));
        self.rec.log(
            format!("{path}/ViewContents"),
            &bpa::ViewContents::new(
                contents
                    .iter()
                    .map(|q| bpc::QueryExpression(q.to_string().into())),
            ),
        )?;
        self.rec.log(
            path.as_str(),
            &bpa::ViewBlueprint::new(bpc::ViewClass(class.to_string().into()))
                .with_display_name(rerun::components::Name(name.to_string().into()))
                .with_space_origin(origin),
        )?;
        Ok(Node { path, id })
    }

    fn prop(&self, node: &Node, name: &str, arch: &dyn AsComponents) -> Result<()> {
        self.rec.log(format!("{}/{name}", node.path), arch)?;
        Ok(())
    }

    fn behave(&self, view: &Node, entity: &str, behavior: bpa::EntityBehavior) -> Result<()> {
        self.rec.log(
            format!(
                "{}/ViewContents/overrides/{}/visualizers",
                view.path,
                entity.trim_start_matches('/')
            ),
            &behavior,
        )?;
        Ok(())
    }

    fn hide(&self, view: &Node, entity: &str) -> Result<()> {
        self.behave(
            view,
            entity,
            bpa::EntityBehavior::new().with_visible(rerun::components::Visible(false.into())),
        )
    }

    fn container(
        &mut self,
        kind: bpc::ContainerKind,
        name: &str,
        children: &[&Node],
        shares: &[f32],
        active: Option<&Node>,
    ) -> Result<Node> {
        let id = self.id(name);
        let path = format!("container/{}", uuid_str(&id));
        let mut arch = bpa::ContainerBlueprint::new(kind)
            .with_display_name(rerun::components::Name(name.to_string().into()))
            .with_contents(
                children
                    .iter()
                    .map(|c| bpc::IncludedContent(c.path.clone().into())),
            );
        match kind {
            bpc::ContainerKind::Horizontal => {
                arch = arch.with_col_shares(shares.iter().map(|s| bpc::ColumnShare((*s).into())))
            }
            bpc::ContainerKind::Vertical => {
                arch = arch.with_row_shares(shares.iter().map(|s| bpc::RowShare((*s).into())))
            }
            bpc::ContainerKind::Grid => {
                arch = arch.with_grid_columns(bpc::GridColumns(2u32.into()));
            }
            _ => {}
        }
        if let Some(a) = active {
            arch = arch.with_active_tab(bpc::ActiveTab(a.path.as_str().into()));
        }
        self.rec.log(path.as_str(), &arch)?;
        Ok(Node { path, id })
    }

    fn plot(&mut self, i: usize) -> Result<Node> {
        let d = &PLOTS[i];
        let v = self.view("TimeSeries", d.title, d.path, &["$origin"])?;
        self.prop(
            &v,
            "PlotLegend",
            &bpa::PlotLegend::new().with_corner(bpc::Corner2D::RightTop),
        )?;
        self.prop(
            &v,
            "TimeAxis",
            &bpa::TimeAxis::new().with_view_range(bpc::TimeRange(self.time_range)),
        )?;
        Ok(v)
    }

    fn plots(&mut self, group: &str, items: &[usize]) -> Result<Node> {
        let nodes = items
            .iter()
            .map(|&i| self.plot(i))
            .collect::<Result<Vec<_>>>()?;
        let refs: Vec<&Node> = nodes.iter().collect();
        self.container(bpc::ContainerKind::Grid, group, &refs, &[], None)
    }
}

/// Builds the default layout as blueprint messages; `window`: plots show
/// that many seconds before the cursor instead of the whole flight.
fn blueprint(m: &Mission, window: Option<f64>) -> Result<Vec<LogMsg>> {
    let (rec, storage) = RecordingStreamBuilder::new(APP_ID)
        .recording_id(format!("{}-blueprint", new_recording_id()))
        .blueprint()
        .memory()?;
    rec.set_time_sequence("blueprint", 0);
    use rerun::datatypes::{TimeInt, TimeRange, TimeRangeBoundary};
    let time_range = match window {
        Some(w) => TimeRange {
            start: TimeRangeBoundary::CursorRelative(TimeInt((-w * 1e9) as i64)),
            end: TimeRangeBoundary::CursorRelative(TimeInt(0)),
        },
        None => TimeRange::EVERYTHING,
    };
    let mut bp = Bp {
        rec,
        seed: 0,
        time_range,
    };

    let v3d = bp.view(
        "3D",
        "3D — NED world (trajectory colour = flight mode)",
        "/world",
        &["/world/**"],
    )?;
    let p0 = m.initial.state.p_ned;
    let target = [p0.x as f32, p0.y as f32, p0.z as f32];
    // The eye follows the aircraft: it tracks the centre of the bounding box of
    // `camera_target` (invisible points around the CG), from the south-west, above.
    bp.prop(
        &v3d,
        "EyeControls3D",
        &bpa::EyeControls3D::new()
            .with_kind(bpc::Eye3DKind::Orbital)
            .with_position([target[0] - 3.5, target[1] - 3.0, target[2] - 1.8])
            .with_look_target(target)
            .with_eye_up([0.0_f32, 0.0, -1.0])
            .with_tracking_entity(rerun::components::EntityPath(paths::CAMERA_TARGET.into())),
    )?;
    bp.prop(
        &v3d,
        "LineGrid3D",
        &bpa::LineGrid3D::new()
            .with_spacing(10.0_f32)
            .with_color(Color::from_unmultiplied_rgba(200, 210, 200, 60)),
    )?;
    bp.hide(&v3d, paths::BODY_AXES)?;
    bp.behave(
        &v3d,
        paths::CAMERA_TARGET,
        bpa::EntityBehavior::new().with_interactive(rerun::components::Interactive(false.into())),
    )?;

    let events = bp.view("TextLog", "events", "/events", &["$origin"])?;
    let modes = bp.view(
        "StateTimeline",
        "flight mode and phase",
        "/modes",
        &["$origin/**"],
    )?;
    // (The state timeline fits its time axis to the data when first shown;
    // live, double-click it to fit again.)
    let mission_doc = bp.view("TextDocument", "mission", "/mission", &["$origin"])?;
    let report_doc = bp.view("TextDocument", "report", "/report", &["$origin"])?;
    let logs = bp.container(
        bpc::ContainerKind::Tabs,
        "log",
        &[&events, &mission_doc, &report_doc],
        &[],
        Some(&events),
    )?;
    let left = bp.container(
        bpc::ContainerKind::Vertical,
        "left",
        &[&v3d, &modes, &logs],
        &[0.62, 0.14, 0.24],
        None,
    )?;

    use ix::*;
    let vtol = bp.plots("VTOL loops", &[POS_NE, ALT, VZ, ATT_V, HEADING, RATE_P])?;
    let fw = bp.plots("fixed-wing loops", &[ROLL_PITCH, YAW, AIRSPEED])?;
    let aero = bp.plots("aerodynamics", &[ALPHA, AIRSPEED, FORCES])?;
    let loops = bp.container(
        bpc::ContainerKind::Tabs,
        "loops",
        &[&vtol, &fw, &aero],
        &[],
        Some(&vtol),
    )?;
    let act_nodes = [THROTTLE, TILT, THRUST]
        .iter()
        .map(|&i| bp.plot(i))
        .collect::<Result<Vec<_>>>()?;
    let act_refs: Vec<&Node> = act_nodes.iter().collect();
    let actuators = bp.container(
        bpc::ContainerKind::Horizontal,
        "actuators",
        &act_refs,
        &[1.0, 1.0, 1.0],
        None,
    )?;
    let right = bp.container(
        bpc::ContainerKind::Vertical,
        "right",
        &[&loops, &actuators],
        &[0.72, 0.28],
        None,
    )?;
    let root = bp.container(
        bpc::ContainerKind::Horizontal,
        "root",
        &[&left, &right],
        &[0.52, 0.48],
        None,
    )?;

    bp.rec.log(
        "viewport",
        &bpa::ViewportBlueprint::new()
            .with_root_container(bpc::RootContainer(root.id.into()))
            .with_auto_layout(false)
            .with_auto_views(false),
    )?;
    bp.rec.log(
        "blueprint_panel",
        &bpa::PanelBlueprint::new().with_state(bpc::PanelState::Collapsed),
    )?;
    bp.rec.log(
        "selection_panel",
        &bpa::PanelBlueprint::new().with_state(bpc::PanelState::Collapsed),
    )?;
    bp.rec.log(
        "time_panel",
        // Follow the latest data: live, the view keeps up with the flight; a
        // file opens at its end, with the whole flight in view (press Home then
        // play to replay it).
        &bpa::TimePanelBlueprint::new()
            .with_state(bpc::PanelState::Collapsed)
            .with_timeline(TIMELINE)
            .with_play_state(bpc::PlayState::Following),
    )?;
    bp.rec
        .flush_blocking()
        .map_err(|e| anyhow!("building the layout: {e}"))?;
    Ok(storage.take())
}

fn send_blueprint(rec: &RecordingStream, msgs: &[LogMsg]) {
    let Some(first) = msgs.first() else { return };
    let cmd = BlueprintActivationCommand {
        blueprint_id: first.store_id().clone(),
        make_active: true,
        make_default: true,
    };
    rec.send_blueprint(msgs.to_vec(), cmd);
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
        assert!((axis - crate::rotors::rotor_axis_body(0.3)).norm() < 1e-6);
    }

    #[test]
    fn the_layout_builds_and_names_its_nodes_like_uuids() {
        let m = crate::mission::Mission::from_toml(
            include_str!("../missions/vtol-steps.toml"),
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
