//! Opening the recording: where it goes (file, spawned, connected or
//! served viewers), the checks before anything is created, and what every
//! stream gets first (the static scene, the corridor, the layout).

use super::*;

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
    /// Don't report the end-of-run lines (file size, viewer losses).
    pub quiet: bool,
    /// Where the logger's notices go (a viewer gone away, the recording's
    /// size, samples dropped): the library prints nothing itself.
    pub notice: fn(&str),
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
    /// Serves the recording `rec` streams to, at `viewer_url`.
    pub(super) fn new(viewer_url: String, rec: RecordingStream) -> Self {
        Self {
            viewer_url,
            rec: Some(rec),
        }
    }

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

pub(super) fn new_recording_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("{}-{:x}-{:x}", APP_ID, nanos, std::process::id())
}

/// Opens the destinations, logs the static scene and the layout.
pub fn open(cfg: &RerunConfig, mission: &Mission) -> Result<Opened, Error> {
    let control_rate = 1.0 / mission.timing.control_period_s;
    if !(cfg.log_rate_hz.is_finite()
        && cfg.log_rate_hz > 0.0
        && cfg.log_rate_hz <= control_rate * (1.0 + 1e-9))
    {
        return Err(Error::LogRate {
            got_hz: cfg.log_rate_hz,
            max_hz: control_rate,
        });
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
            let rec = builder().save(path).map_err(|source| Error::Create {
                path: path.clone(),
                source,
            })?;
            banner.push(format!("saving the recording to {}", path.display()));
            Some(Dest::new(rec, FILE_CHUNK_ROWS, FILE_FLUSH_WALL))
        }
        None => None,
    };

    // The live viewers' tabs follow the flight mode.
    let mut follow = None;
    // Computed once (≈0.6 s in a dev build), logged statically to each stream.
    let corridor = vskye_core::trim::default_corridor(&mission.airframe);
    for (d, window, is_live) in file
        .iter()
        .map(|d| (d, None, false))
        .chain(live.iter().map(|d| (d, cfg.live_plot_window_s, true)))
    {
        d.rec.set_log_tick_enabled(false);
        d.rec.set_log_time_enabled(false);
        log_static_scene(&d.rec, mission)?;
        if mission.sensors.enabled {
            sensed::log_static_estimate(&d.rec)?;
        }
        log_corridor_columns(&d.rec, &mission.airframe, &corridor)?;
        let layout = blueprint(mission, window)?;
        send_blueprint(&d.rec, &layout.msgs);
        follow = follow.or(is_live.then_some(layout.follow));
    }

    let serving = serving_url.map(|url| Serving {
        viewer_url: url,
        rec: live.as_ref().map(|d| d.rec.clone()),
    });
    let live_names = cfg.live.iter().map(live_name).collect();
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
        notice: cfg.notice,
        flown: Flown::default(),
        spectra: spectra::Collector::default(),
        control_rate_hz: control_rate,
        follow,
    };
    Ok(Opened {
        sink,
        serving,
        banner,
    })
}

/// How a live destination is named in the notices.
fn live_name(t: &LiveTarget) -> String {
    match t {
        LiveTarget::Spawn { port } => format!("spawned, port {port}"),
        LiveTarget::Connect { url } => url.clone(),
        LiveTarget::Serve {
            bind, grpc_port, ..
        } => format!("served on {bind}:{grpc_port}"),
    }
}

fn check_writable(path: &Path) -> Result<(), Error> {
    if path.is_dir() {
        return Err(Error::FileIsDirectory(path.to_path_buf()));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(Error::NoDirectory(dir.to_path_buf()));
        }
    }
    Ok(())
}
