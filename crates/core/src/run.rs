//! Runs a simulation on its own thread and feeds its samples to sinks on
//! another: the threads only move data.
//!
//! The simulation thread never waits on a live viewer: samples go through a
//! bounded channel, and when no sink needs every sample (live streaming
//! only) a full channel drops the sample and counts it. When a file is being
//! written the send blocks instead, so nothing meant for the file is lost.

use crate::sim::{Report, Simulation, StepOutput};
use crate::telemetry::Event;
use crossbeam_channel::{bounded, Receiver, Sender, TrySendError};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A sink's failure: whatever error type the sink has, with its causes.
pub type SinkError = Box<dyn std::error::Error + Send + Sync>;

/// Where samples go. Implementations do I/O; errors stop that sink only.
pub trait Sink: Send {
    /// The sink's name, in its error messages.
    fn name(&self) -> &str;
    /// Takes one control step's output.
    fn sample(&mut self, out: &StepOutput) -> Result<(), SinkError>;
    /// Called once at the end with the final report and the drop count.
    fn finish(&mut self, report: &Report, dropped: u64) -> Result<(), SinkError>;
}

/// An error and its causes on one line: `what: why: why`.
fn one_line(e: &(dyn std::error::Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cause = c.source();
    }
    s
}

/// Time pacing of the simulation thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// As fast as possible.
    Fast,
    /// `x` simulated seconds per wall second.
    Speed(f64),
}

/// Commands into the simulation thread (keyboard, tests).
pub enum Control {
    /// Apply a setpoint command at the next control step.
    Apply(crate::setpoint::SetpointCommand),
    /// Pause (true) or resume (false) the simulated clock.
    Pause(bool),
    /// Pace at this many simulated seconds per wall second.
    SetSpeed(f64),
    /// End the run (as the stop flag does).
    Stop,
}

/// Options of a run.
pub struct RunOptions {
    /// How fast the simulated clock runs against the wall clock.
    pub pacing: Pacing,
    /// Every sample must reach the sinks (a file is written).
    pub lossless: bool,
    /// Set from anywhere (Ctrl-C, a UI) to end the run at the next step.
    pub stop: Arc<AtomicBool>,
    /// Commands into the simulation thread, if anything sends them.
    pub controls: Option<Receiver<Control>>,
    /// Status updates (every control step) for a UI, lossy.
    pub status: Option<Sender<crate::telemetry::Sample>>,
}

/// What a run produced.
pub struct RunResult {
    /// The simulation's final report.
    pub report: Report,
    /// Samples dropped on a full channel (lossy runs only).
    pub dropped: u64,
    /// One line per sink that failed: `name: error: cause`.
    pub sink_errors: Vec<String>,
}

enum Msg {
    Step(Box<StepOutput>),
    End(Box<Report>, u64),
}

/// The sink thread: feeds each message to the sinks that have not failed,
/// and at the end finishes them all; returns the final report and drop
/// count, and the sinks' errors.
fn consume(
    rx: Receiver<Msg>,
    mut sinks: Vec<Box<dyn Sink>>,
) -> (Option<(Report, u64)>, Vec<String>) {
    let mut errors = Vec::new();
    let mut alive: Vec<bool> = vec![true; sinks.len()];
    let mut result = None;
    for msg in rx {
        match msg {
            Msg::Step(out) => {
                for (i, s) in sinks.iter_mut().enumerate() {
                    if alive[i] {
                        if let Err(e) = s.sample(&out) {
                            errors.push(format!("{}: {}", s.name(), one_line(&*e)));
                            alive[i] = false;
                        }
                    }
                }
            }
            Msg::End(report, dropped) => {
                for s in sinks.iter_mut() {
                    if let Err(e) = s.finish(&report, dropped) {
                        errors.push(format!("{}: {}", s.name(), one_line(&*e)));
                    }
                }
                result = Some((*report, dropped));
                break;
            }
        }
    }
    (result, errors)
}

/// Runs `sim` to its end (or until `stop`) with `sinks`, returning the report.
pub fn run(mut sim: Simulation, sinks: Vec<Box<dyn Sink>>, opts: RunOptions) -> RunResult {
    let (tx, rx) = bounded::<Msg>(4096);
    let consumer = std::thread::Builder::new()
        .name("sinks".into())
        .spawn(move || consume(rx, sinks))
        .expect("spawning the sink thread");

    let started = Instant::now();
    let mut dropped = 0u64;
    let mut carried: Vec<Event> = Vec::new();
    // A panic in the simulation must not kill the sink thread mid-write:
    // catch it, let the sinks finish (files get their footers), re-raise.
    let stepped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut pacing = opts.pacing;
        let mut paused = false;
        let mut paced_from = (Instant::now(), sim.time());
        loop {
            if let Some(rx) = &opts.controls {
                while let Ok(c) = rx.try_recv() {
                    match c {
                        Control::Apply(cmd) => sim.apply(cmd),
                        Control::Pause(p) => {
                            paused = p;
                            paced_from = (Instant::now(), sim.time());
                        }
                        Control::SetSpeed(x) => {
                            pacing = Pacing::Speed(x);
                            paced_from = (Instant::now(), sim.time());
                        }
                        Control::Stop => opts.stop.store(true, Ordering::SeqCst),
                    }
                }
            }
            if opts.stop.load(Ordering::SeqCst) {
                sim.stop();
            }
            if paused && !sim.finished() {
                std::thread::sleep(Duration::from_millis(10));
                continue;
            }
            let out = sim.step();
            if let Some(st) = &opts.status {
                let _ = st.try_send(out.sample.clone());
            }
            let mut out = out;
            if !carried.is_empty() {
                // Events of dropped samples ride on the next sample that gets through.
                out.events.splice(0..0, carried.drain(..));
            }
            let msg = Msg::Step(Box::new(out));
            if opts.lossless {
                if tx.send(msg).is_err() {
                    break;
                }
            } else {
                match tx.try_send(msg) {
                    Ok(()) => {}
                    Err(TrySendError::Full(msg)) => {
                        dropped += 1;
                        if let Msg::Step(out) = msg {
                            carried.extend(out.events);
                        }
                    }
                    Err(TrySendError::Disconnected(_)) => break,
                }
            }
            if sim.finished() {
                break;
            }
            if let Pacing::Speed(x) = pacing {
                let due = paced_from.0
                    + Duration::from_secs_f64((sim.time() - paced_from.1) / x.max(1e-6));
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                } else if now - due > Duration::from_secs_f64(1.0) {
                    // Far behind (slow sink or machine): re-anchor instead of racing.
                    paced_from = (now, sim.time());
                }
            }
        }
    }));
    if let Err(panic) = stepped {
        drop(tx);
        let _ = consumer.join();
        std::panic::resume_unwind(panic);
    }
    let report = sim.report(started.elapsed().as_secs_f64());
    let _ = tx.send(Msg::End(Box::new(report.clone()), dropped));
    drop(tx);
    let (result, sink_errors) = consumer
        .join()
        .unwrap_or((None, vec!["the sink thread panicked".into()]));
    let (report, dropped) = result.unwrap_or((report, dropped));
    RunResult {
        report,
        dropped,
        sink_errors,
    }
}
