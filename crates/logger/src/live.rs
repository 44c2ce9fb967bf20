//! Live destinations: a bounded, lossy queue and a forwarding thread per
//! viewer, so a slow or vanished viewer never holds up the flight.

use super::Error;
#[cfg(feature = "serve")]
use super::Port;
use super::*;

#[derive(Default)]
pub(super) struct LiveStats {
    /// Chunks dropped because a viewer's queue was full.
    pub(super) dropped_msgs: AtomicU64,
    /// Rows in them.
    pub(super) dropped_rows: AtomicU64,
    /// Chunks not sent because the viewer had gone.
    pub(super) lost_msgs: AtomicU64,
    pub(super) gone: AtomicBool,
}

pub(super) enum Inner {
    Grpc(GrpcSink),
    /// The served web viewer (and, in the tests, a slow viewer).
    #[cfg_attr(not(feature = "serve"), allow(dead_code))]
    Other(Box<dyn LogSink>),
}

impl Inner {
    pub(super) fn sink(&self) -> &dyn LogSink {
        match self {
            Inner::Grpc(g) => g,
            Inner::Other(s) => s.as_ref(),
        }
    }
    pub(super) fn gone(&self) -> bool {
        matches!(self, Inner::Grpc(g) if matches!(g.status(), GrpcSinkConnectionState::Disconnected(_)))
    }
}

/// Feeds one viewer from a bounded queue on its own thread, so that a slow
/// or vanished viewer never blocks the logger.
pub(super) struct Forwarder {
    pub(super) tx: Mutex<Option<crossbeam_channel::Sender<LogMsg>>>,
    pub(super) pending: Arc<AtomicUsize>,
    pub(super) stats: Arc<LiveStats>,
    pub(super) inner: Arc<Inner>,
    pub(super) done: crossbeam_channel::Receiver<()>,
}

pub(super) fn rows_of(msg: &LogMsg) -> u64 {
    match msg {
        LogMsg::ArrowMsg(_, m) => m.batch.num_rows() as u64,
        _ => 0,
    }
}

impl Forwarder {
    pub(super) fn new(inner: Inner, stats: Arc<LiveStats>) -> Self {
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

/// Whether something listens at `addr` (host:port).
pub(super) fn probe(addr: &str) -> std::io::Result<()> {
    let mut last = None;
    for a in addr.to_socket_addrs()? {
        match TcpStream::connect_timeout(&a, Duration::from_secs(2)) {
            Ok(_) => return Ok(()),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!("no address for {addr}"),
        )
    }))
}

/// Whether a child process has exited (Linux: it is gone or a zombie).
pub(super) fn exited(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the command name in parentheses.
        Ok(stat) => stat
            .rsplit(')')
            .next()
            .is_some_and(|rest| rest.trim_start().starts_with('Z')),
        Err(_) => Path::new("/proc/self").exists(),
    }
}

pub(super) fn port_open(port: u16) -> bool {
    TcpStream::connect_timeout(&([127, 0, 0, 1], port).into(), Duration::from_millis(500)).is_ok()
}

pub(super) fn open_live(
    target: &LiveTarget,
    stats: &Arc<LiveStats>,
    banner: &mut Vec<String>,
) -> Result<(Forwarder, Option<String>), Error> {
    match target {
        LiveTarget::Connect { url } => {
            let uri: re_uri::ProxyUri = url.parse().map_err(|e| Error::NotAViewerUrl {
                url: url.clone(),
                reason: format!("{e}"),
            })?;
            let addr = format!("{}:{}", uri.origin.host, uri.origin.port);
            probe(&addr).map_err(|source| Error::Unreachable {
                url: url.clone(),
                source,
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
                    | rerun::SpawnError::ExecutableNotFound { .. } => Error::NoViewerOnPath,
                    e => Error::Spawn(e),
                })?;
                let start = Instant::now();
                while !port_open(port) {
                    let exited = info.child_pid.is_some_and(exited);
                    if exited {
                        return Err(Error::ViewerExited);
                    }
                    if start.elapsed() > Duration::from_secs(20) {
                        return Err(Error::ViewerSilent(port));
                    }
                    std::thread::sleep(Duration::from_millis(100));
                }
                banner.push(format!("started the Rerun viewer (port {port})"));
            }
            let url = format!("rerun+http://127.0.0.1:{port}/proxy");
            let uri: re_uri::ProxyUri = url.parse().map_err(|e| Error::NotAViewerUrl {
                url: url.clone(),
                reason: format!("{e}"),
            })?;
            Ok((
                Forwarder::new(Inner::Grpc(GrpcSink::new(uri)), stats.clone()),
                None,
            ))
        }
        #[cfg(not(feature = "serve"))]
        LiveTarget::Serve { .. } => Err(Error::NoWebViewer),
        #[cfg(feature = "serve")]
        LiveTarget::Serve {
            bind,
            grpc_port,
            web_port,
        } => {
            for (port, which) in [(*grpc_port, Port::Grpc), (*web_port, Port::Web)] {
                TcpListener::bind((bind.as_str(), port)).map_err(|source| Error::Listen {
                    bind: bind.clone(),
                    port,
                    which,
                    source,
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
            .map_err(|e| Error::WebViewer(Box::new(e)))?;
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
