//! Flying live from the keyboard (`vskye-viz --keys`): the terminal
//! session. What a key means is the library's ([`vskye_core::keyboard`]).
//!
//! The simulation runs on its own thread through [`vskye_core::run::run`],
//! paced in real time (or `--speed`), with the usual sinks (CSV, report,
//! the Rerun recording). This thread owns the terminal: it reads keys in
//! raw mode, turns them into `SetpointCommand`s sent down the same
//! [`Control`] channel a script's `[[inputs]]` replay uses, and draws a
//! status line from the status channel, with the event log above it.
//!
//! The terminal is restored on every way out: normal end, quit key, error
//! (a drop guard), Ctrl-C (a key event in raw mode), SIGTERM (the stop
//! flag ends the run, then the guard) and panic (a hook).

use anyhow::{bail, Context, Result};
use crossbeam_channel::{bounded, unbounded, Receiver, Sender};
use crossterm::event::{self, Event as TermEvent, KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use crossterm::{cursor, queue, style, terminal};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use vskye_core::keyboard::{
    action_for, fixed_wing_keys, recorded_inputs, script_toml, Action, Key, KEY_MAP, MAX_SPEED,
    MIN_SPEED,
};
use vskye_core::mission::Mission;
use vskye_core::run::{run, Control, Pacing, RunOptions, RunResult, Sink, SinkError};
use vskye_core::sim::{Outcome, Report, Simulation, StepOutput};
use vskye_core::telemetry::{Event, Mode, References, Sample};

/// Options of a keyboard session besides the run's.
pub struct KeysOptions {
    /// Write the session as a replayable mission here.
    pub record_script: Option<PathBuf>,
    /// The mission's TOML text, re-serialised into the script.
    pub mission_text: String,
    /// Print the event log above the status line.
    pub show_events: bool,
}

/// Forwards every event to the terminal thread.
struct EventTap(Sender<Event>);

impl Sink for EventTap {
    fn name(&self) -> &str {
        "keyboard events"
    }
    fn sample(&mut self, out: &StepOutput) -> Result<(), SinkError> {
        for e in &out.events {
            let _ = self.0.send(e.clone());
        }
        Ok(())
    }
    fn finish(&mut self, _: &Report, _: u64) -> Result<(), SinkError> {
        Ok(())
    }
}

static RAW_ACTIVE: AtomicBool = AtomicBool::new(false);

/// Leaves raw mode and shows the cursor; safe to call twice.
fn restore_terminal() {
    if RAW_ACTIVE.swap(false, Ordering::SeqCst) {
        let _ = terminal::disable_raw_mode();
        let mut out = std::io::stdout();
        let _ = crossterm::execute!(out, cursor::Show, style::Print("\r\n"));
        let _ = out.flush();
    }
}

/// Raw mode for as long as it lives.
struct TerminalGuard;

impl TerminalGuard {
    fn enter() -> Result<Self> {
        static HOOK: std::sync::Once = std::sync::Once::new();
        HOOK.call_once(|| {
            let previous = std::panic::take_hook();
            std::panic::set_hook(Box::new(move |info| {
                restore_terminal();
                previous(info);
            }));
        });
        terminal::enable_raw_mode().context("switching the terminal to raw mode")?;
        RAW_ACTIVE.store(true, Ordering::SeqCst);
        let mut out = std::io::stdout();
        crossterm::execute!(out, cursor::Hide).context("writing to the terminal")?;
        Ok(Self)
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        restore_terminal();
    }
}

/// The status line: mode, position, setpoint, airspeed, time, speed.
/// `refs` are the last references flown (the final sample of a stopped
/// run carries none).
pub fn status_line(s: &Sample, refs: &References, speed: f64, paused: bool) -> String {
    let p = s.state.p_ned;
    let r = refs;
    // -0.0 prints as "-0.0".
    let alt = |z: f64| -z + 0.0;
    let setpoint = if fixed_wing_keys(s.mode) {
        let mut v = vec![format!("alt {:.1} m", alt(r.p_ned.z))];
        if let Some(b) = r.bearing {
            v.push(format!("brg {:.0}°", b.to_degrees().rem_euclid(360.0)));
        }
        if let Some(a) = r.airspeed {
            v.push(format!("V {a:.1} m/s"));
        }
        v.join(" ")
    } else {
        let mut v = format!(
            "N {:.1} E {:.1} alt {:.1} m",
            r.p_ned.x + 0.0,
            r.p_ned.y + 0.0,
            alt(r.p_ned.z)
        );
        if let Some(h) = r.heading {
            v.push_str(&format!(" hdg {:.0}°", h.to_degrees().rem_euclid(360.0)));
        }
        v
    };
    let speed = if speed.is_finite() {
        format!("×{}", fmt_speed(speed))
    } else {
        "max".into()
    };
    format!(
        "{} {:<6} t {:>7.2} s {}{} | pos N {:.1} E {:.1} alt {:.1} m | set {} | airspeed {:.1} m/s | ? keys, q quit",
        if paused { "PAUSED" } else { "▶" },
        s.mode.name(),
        s.t,
        speed,
        if s.on_ground { " (on ground)" } else { "" },
        p.x + 0.0,
        p.y + 0.0,
        alt(p.z),
        setpoint,
        s.airspeed,
    )
}

fn fmt_speed(x: f64) -> String {
    if x >= 1.0 {
        format!("{x}")
    } else {
        format!("1/{}", (1.0 / x).round())
    }
}

struct Screen {
    out: std::io::Stdout,
    width: usize,
}

impl Screen {
    fn line(&mut self, text: &str) -> Result<()> {
        queue!(
            self.out,
            cursor::MoveToColumn(0),
            terminal::Clear(terminal::ClearType::CurrentLine),
            style::Print(text),
            style::Print("\r\n")
        )?;
        Ok(())
    }
    fn status(&mut self, text: &str) -> Result<()> {
        if let Ok((w, _)) = terminal::size() {
            self.width = w.max(20) as usize;
        }
        let clipped: String = text.chars().take(self.width.saturating_sub(1)).collect();
        queue!(
            self.out,
            cursor::MoveToColumn(0),
            terminal::Clear(terminal::ClearType::CurrentLine),
            style::Print(clipped)
        )?;
        self.out.flush()?;
        Ok(())
    }
}

/// Flies `sim` from the keyboard until the mission ends or the user
/// quits; returns the run's result once the sinks are finished and the
/// terminal is restored. `opts.controls` and `opts.status` are set here.
pub fn fly(
    sim: Simulation,
    mut sinks: Vec<Box<dyn Sink>>,
    mut opts: RunOptions,
    keys: KeysOptions,
) -> Result<RunResult> {
    if !std::io::stdin().is_terminal() || !std::io::stdout().is_terminal() {
        bail!("--keys needs an interactive terminal (stdin and stdout must be a TTY)");
    }
    let mission = sim.mission.clone();
    let ts = sim.control_period();
    let (ctl_tx, ctl_rx) = unbounded::<Control>();
    let (status_tx, status_rx) = bounded::<Sample>(8192);
    let (event_tx, event_rx) = unbounded::<Event>();
    sinks.push(Box::new(EventTap(event_tx)));
    let mut speed = match opts.pacing {
        Pacing::Speed(x) => x,
        Pacing::Fast => f64::INFINITY,
    };
    opts.controls = Some(ctl_rx);
    opts.status = Some(status_tx);
    let stop = opts.stop.clone();

    let guard = TerminalGuard::enter()?;
    let runner = std::thread::Builder::new()
        .name("simulation".into())
        .spawn(move || run(sim, sinks, opts))
        .context("spawning the simulation thread")?;
    let ui = ui_loop(
        &mission,
        &ctl_tx,
        &status_rx,
        &event_rx,
        &stop,
        &runner,
        &mut speed,
        keys.show_events,
    );
    // Whatever ended the loop, end the run and wait for the sinks.
    if !runner.is_finished() {
        let _ = ctl_tx.send(Control::Pause(false));
        let _ = ctl_tx.send(Control::Stop);
        stop.store(true, Ordering::SeqCst);
    }
    let result = runner.join();
    let mut screen = Screen {
        out: std::io::stdout(),
        width: 80,
    };
    if keys.show_events {
        for e in event_rx.try_iter() {
            let _ = screen.line(&e.to_string());
        }
    }
    if let Ok(latest) = &ui {
        let mut latest = latest.clone();
        status_rx.try_iter().for_each(|s| latest.update(s));
        if let Some(s) = &latest.sample {
            let _ = screen.status(&status_line(s, &latest.refs, speed, false));
        }
    }
    drop(guard);
    let result = match result {
        Ok(r) => r,
        Err(_) => bail!("the simulation thread panicked"),
    };
    ui?;
    if let Some(path) = &keys.record_script {
        let inputs = recorded_inputs(&result.report, ts);
        let duration = if result.report.outcome == Outcome::Stopped {
            // The replay ends where the session was quit.
            Some(result.report.sim_time_s.max(ts))
        } else {
            mission.duration_s
        };
        let text = script_toml(&keys.mission_text, &mission, &inputs, duration)?;
        Mission::from_toml(&text, &path.display().to_string(), None)
            .map_err(|e| anyhow::anyhow!("the recorded script does not check: {e}"))?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        eprintln!(
            "recorded {} setpoint change(s) to {}",
            inputs.len(),
            path.display()
        );
    }
    Ok(result)
}

#[allow(clippy::too_many_arguments)]
fn ui_loop(
    mission: &Mission,
    ctl: &Sender<Control>,
    status: &Receiver<Sample>,
    events: &Receiver<Event>,
    stop: &AtomicBool,
    runner: &std::thread::JoinHandle<RunResult>,
    speed: &mut f64,
    show_events: bool,
) -> Result<Latest> {
    let mut screen = Screen {
        out: std::io::stdout(),
        width: 80,
    };
    let name = if mission.name.is_empty() {
        mission.source.as_str()
    } else {
        mission.name.as_str()
    };
    screen.line(&format!(
        "flying `{name}` from the keyboard — ? for the key map, q to quit"
    ))?;
    if !mission.open_loop.is_empty() {
        screen.line("open-loop mission: setpoint keys do nothing (no controller runs)")?;
    }
    let mut last = Latest::default();
    let mut paused = false;
    let mut quitting = false;
    loop {
        if runner.is_finished() {
            break;
        }
        if stop.load(Ordering::SeqCst) && !quitting {
            // SIGTERM / external stop: the run is ending.
            quitting = true;
            let _ = ctl.send(Control::Pause(false));
        }
        if event::poll(Duration::from_millis(40)).context("reading the terminal")? {
            if let TermEvent::Key(key) = event::read().context("reading the terminal")? {
                if matches!(key.kind, KeyEventKind::Press | KeyEventKind::Repeat) && !quitting {
                    let mode = last.sample.as_ref().map_or(Mode::Vtol, |s| s.mode);
                    match action_for(library_key(&key), mode) {
                        Action::Command(c) => {
                            let _ = ctl.send(Control::Apply(c));
                        }
                        Action::TogglePause => {
                            paused = !paused;
                            let _ = ctl.send(Control::Pause(paused));
                        }
                        Action::Faster => {
                            *speed = if speed.is_finite() {
                                (*speed * 2.0).min(MAX_SPEED)
                            } else {
                                MAX_SPEED
                            };
                            let _ = ctl.send(Control::SetSpeed(*speed));
                        }
                        Action::Slower => {
                            *speed = if speed.is_finite() {
                                (*speed / 2.0).max(MIN_SPEED)
                            } else {
                                MAX_SPEED
                            };
                            let _ = ctl.send(Control::SetSpeed(*speed));
                        }
                        Action::Help => {
                            for l in KEY_MAP {
                                screen.line(l)?;
                            }
                        }
                        Action::Quit => {
                            quitting = true;
                            let _ = ctl.send(Control::Pause(false));
                            let _ = ctl.send(Control::Stop);
                        }
                        Action::None => {}
                    }
                }
            }
        }
        status.try_iter().for_each(|s| last.update(s));
        for e in events.try_iter() {
            if show_events {
                screen.line(&e.to_string())?;
            }
        }
        if let Some(s) = &last.sample {
            screen.status(&status_line(s, &last.refs, *speed, paused))?;
        }
    }
    Ok(last)
}

/// The newest sample, and the newest references actually flown.
#[derive(Clone, Default)]
struct Latest {
    sample: Option<Sample>,
    refs: References,
}

impl Latest {
    fn update(&mut self, s: Sample) {
        if s.refs != References::default() {
            self.refs = s.refs;
        }
        self.sample = Some(s);
    }
}

/// The terminal's key event as the library's [`Key`].
fn library_key(key: &KeyEvent) -> Key {
    match key.code {
        KeyCode::Char(c) if key.modifiers.contains(KeyModifiers::CONTROL) => Key::Ctrl(c),
        _ if key.modifiers.contains(KeyModifiers::CONTROL) => Key::Other,
        KeyCode::Char(c) => Key::Char(c),
        KeyCode::Up => Key::Up,
        KeyCode::Down => Key::Down,
        KeyCode::Left => Key::Left,
        KeyCode::Right => Key::Right,
        KeyCode::PageUp => Key::PageUp,
        KeyCode::PageDown => Key::PageDown,
        KeyCode::Esc => Key::Esc,
        _ => Key::Other,
    }
}
