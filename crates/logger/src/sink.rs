//! The sink: samples and events in, rows and chunks out to each destination.

use super::*;

/// The trajectory as segment entities of at most [`TRAJ_SEGMENT`] points.
pub(super) struct Trajectory {
    pub(super) index: usize,
    pub(super) mode: Option<Mode>,
    pub(super) points: Vec<[f32; 3]>,
    pub(super) last_t: f64,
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
    pub(super) file: Option<Dest>,
    pub(super) live: Option<Dest>,
    pub(super) save: Option<PathBuf>,
    pub(super) live_stats: Arc<LiveStats>,
    pub(super) live_gone_reported: bool,
    pub(super) live_names: Vec<String>,
    pub(super) log_rate_hz: f64,
    pub(super) next_log_t: f64,
    pub(super) logged_rows: u64,
    pub(super) traj: Trajectory,
    pub(super) held: Held,
    /// The last sample, when the log rate skipped it.
    pub(super) unlogged: Option<Sample>,
    pub(super) mode: Option<Mode>,
    pub(super) last_t: f64,
    pub(super) quiet: bool,
    pub(super) notice: fn(&str),
    /// The flown path on the transition corridor.
    pub(super) flown: Flown,
    /// The current phase's rates and commands, for its spectra.
    pub(super) spectra: spectra::Collector,
    /// The control rate (Hz): every sample's rate.
    pub(super) control_rate_hz: f64,
    /// The live viewers' tab switches (`None` without a live viewer).
    pub(super) follow: Option<Follow>,
}

impl RerunSink {
    pub(super) fn dests(&mut self) -> impl Iterator<Item = &mut Dest> {
        self.file.iter_mut().chain(self.live.iter_mut())
    }

    pub(super) fn each(
        &mut self,
        t: f64,
        f: impl Fn(&RecordingStream) -> Result<()>,
    ) -> Result<()> {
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

    fn log_spectra(&mut self, done: spectra::Finished) -> Result<()> {
        self.each(done.t, |rec| {
            for (path, chart) in &done.charts {
                rec.log(path.as_str(), chart)?;
            }
            Ok(())
        })
    }

    fn log_mode(&mut self, t: f64, mode: Mode) -> Result<()> {
        if self.mode != Some(mode) {
            self.each(t, |rec| {
                Ok(rec.log(paths::MODE, &StateChange::single(mode.name()))?)
            })?;
            self.mode = Some(mode);
            if let (Some(f), Some(d)) = (&mut self.follow, &self.live) {
                if let Some(msgs) = f.update(mode)? {
                    follow::send_update(&d.rec, msgs);
                }
            }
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
        if let Some(done) = self.spectra.push(s, self.control_rate_hz) {
            self.log_spectra(done)?;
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
        if let Some(done) = self.spectra.finish(self.control_rate_hz) {
            self.log_spectra(done)?;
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
