//! Flying live from the keyboard (`vskye-viz --keys`).
//!
//! The simulation runs on its own thread through [`crate::run::run`], paced
//! in real time (or `--speed`), with the usual sinks (CSV, report, the
//! Rerun recording). This thread owns the terminal: it reads keys in raw
//! mode, turns them into [`SetpointCommand`]s sent down the same
//! [`Control`] channel a script's `[[inputs]]` replay uses, and draws a
//! status line from the status channel, with the event log above it.
//!
//! The terminal is restored on every way out: normal end, quit key, error
//! (a drop guard), Ctrl-C (a key event in raw mode), SIGTERM (the stop
//! flag ends the run, then the guard) and panic (a hook).
//!
//! `--record-script FILE.toml` writes the mission that was flown with the
//! setpoint changes of the session (`Report::inputs`, the commands the
//! simulation applied) as `[[inputs]]`, at the control steps they took
//! effect: flying that file reproduces the trajectory.

use crate::mission::Mission;
use crate::run::{run, Control, Pacing, RunOptions, RunResult, Sink};
use crate::setpoint::SetpointCommand;
use crate::sim::{Outcome, Report, Simulation, StepOutput};
use crate::telemetry::{Event, Mode, References, Sample};
use anyhow::{bail, Context, Result};
use crossbeam_channel::{bounded, unbounded, Receiver, Sender};
use crossterm::event::{self, Event as TermEvent, KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use crossterm::{cursor, queue, style, terminal};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// VTOL position nudge per key press (m).
pub const MOVE_STEP_M: f64 = 1.0;
/// Heading / bearing nudge per key press (deg).
pub const TURN_STEP_DEG: f64 = 10.0;
/// Fixed-wing altitude nudge per key press (m).
pub const ALTITUDE_STEP_M: f64 = 5.0;
/// Fixed-wing airspeed nudge per key press (m/s).
pub const AIRSPEED_STEP_M_S: f64 = 1.0;
/// Speed-factor range of `[` / `]`.
pub const MIN_SPEED: f64 = 1.0 / 16.0;
pub const MAX_SPEED: f64 = 64.0;

/// The key map, as `?` prints it.
pub const KEY_MAP: &[&str] = &[
    "keys                 VTOL (hover)              fixed wing",
    "  ↑ / w              north +1 m                airspeed +1 m/s",
    "  ↓ / s              south 1 m                 airspeed −1 m/s",
    "  → / d              east +1 m                 bearing +10°",
    "  ← / a              west 1 m                  bearing −10°",
    "  PgUp / r           up +1 m                   altitude +5 m",
    "  PgDn / f           down 1 m                  altitude −5 m",
    "  . / >              heading +10° (clockwise)  bearing +10°",
    "  , / <              heading −10°              bearing −10°",
    "  t                  transition to fixed wing",
    "  b                                            back-transition to hover",
    "  l                  land here                 land",
    "  space / p          pause / resume",
    "  ] / +              run twice as fast (up to ×64)",
    "  [ / -              run half as fast (down to ×1/16)",
    "  ? / h              this key map",
    "  q / Esc / Ctrl-C   quit (the recording is finished)",
    "The first nudge hands the aircraft to you: the mission's guidance stops and your setpoint is held.",
];

/// What a key does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    Command(SetpointCommand),
    TogglePause,
    Faster,
    Slower,
    Help,
    Quit,
    None,
}

/// Whether the fixed-wing half of the key map applies in `mode`.
pub fn fixed_wing_keys(mode: Mode) -> bool {
    matches!(mode, Mode::FixedWing | Mode::Transition)
}

/// Maps a key press to its action in the given flight mode.
pub fn action_for(key: &KeyEvent, mode: Mode) -> Action {
    use SetpointCommand as C;
    if key.modifiers.contains(KeyModifiers::CONTROL) {
        return match key.code {
            KeyCode::Char('c') | KeyCode::Char('d') => Action::Quit,
            _ => Action::None,
        };
    }
    let fw = fixed_wing_keys(mode);
    let mv = |n: f64, e: f64, u: f64| {
        Action::Command(C::Move {
            north_m: n,
            east_m: e,
            up_m: u,
        })
    };
    let turn = |d: f64| Action::Command(C::Turn { delta_deg: d });
    let s = MOVE_STEP_M;
    match key.code {
        KeyCode::Up | KeyCode::Char('w') => {
            if fw {
                Action::Command(C::Airspeed {
                    delta_m_s: AIRSPEED_STEP_M_S,
                })
            } else {
                mv(s, 0.0, 0.0)
            }
        }
        KeyCode::Down | KeyCode::Char('s') => {
            if fw {
                Action::Command(C::Airspeed {
                    delta_m_s: -AIRSPEED_STEP_M_S,
                })
            } else {
                mv(-s, 0.0, 0.0)
            }
        }
        KeyCode::Right | KeyCode::Char('d') => {
            if fw {
                turn(TURN_STEP_DEG)
            } else {
                mv(0.0, s, 0.0)
            }
        }
        KeyCode::Left | KeyCode::Char('a') => {
            if fw {
                turn(-TURN_STEP_DEG)
            } else {
                mv(0.0, -s, 0.0)
            }
        }
        KeyCode::PageUp | KeyCode::Char('r') => {
            if fw {
                Action::Command(C::Altitude {
                    delta_m: ALTITUDE_STEP_M,
                })
            } else {
                mv(0.0, 0.0, s)
            }
        }
        KeyCode::PageDown | KeyCode::Char('f') => {
            if fw {
                Action::Command(C::Altitude {
                    delta_m: -ALTITUDE_STEP_M,
                })
            } else {
                mv(0.0, 0.0, -s)
            }
        }
        KeyCode::Char('.') | KeyCode::Char('>') => turn(TURN_STEP_DEG),
        KeyCode::Char(',') | KeyCode::Char('<') => turn(-TURN_STEP_DEG),
        KeyCode::Char('t') => Action::Command(C::Transition),
        KeyCode::Char('b') => Action::Command(C::BackTransition),
        KeyCode::Char('l') => Action::Command(C::Land),
        KeyCode::Char(' ') | KeyCode::Char('p') => Action::TogglePause,
        KeyCode::Char(']') | KeyCode::Char('+') | KeyCode::Char('=') => Action::Faster,
        KeyCode::Char('[') | KeyCode::Char('-') => Action::Slower,
        KeyCode::Char('?') | KeyCode::Char('h') => Action::Help,
        KeyCode::Char('q') | KeyCode::Esc => Action::Quit,
        _ => Action::None,
    }
}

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
    fn sample(&mut self, out: &StepOutput) -> Result<()> {
        for e in &out.events {
            let _ = self.0.send(e.clone());
        }
        Ok(())
    }
    fn finish(&mut self, _: &Report, _: u64) -> Result<()> {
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
                    match action_for(&key, mode) {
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

/// The setpoint changes a run applied (`Report::inputs`: live and
/// scripted, ignored ones too, in order), with their times written as the
/// exact control-step times (`k / rate`) so they print as short decimals
/// and map back to the same step.
pub fn recorded_inputs(report: &Report, ts: f64) -> Vec<(f64, SetpointCommand)> {
    let rate = 1.0 / ts;
    let whole_rate = (rate - rate.round()).abs() < 1e-9;
    report
        .inputs
        .iter()
        .map(|(t, c)| {
            let k = (t / ts).round();
            (if whole_rate { k / rate.round() } else { k * ts }, *c)
        })
        .collect()
}

/// One `[[inputs]]` entry, as (key, TOML value): `t` and `command` first.
fn input_fields(t: f64, c: &SetpointCommand) -> Vec<(String, toml::Value)> {
    let mut table = c.to_table();
    let command = table.remove("command").expect("serde writes the tag");
    [
        ("t".to_string(), toml::Value::Float(t)),
        ("command".into(), command),
    ]
    .into_iter()
    .chain(table)
    .collect()
}

/// The mission that reproduces a session: the original text re-serialised
/// with the settings the run actually used (duration, gain set, airframe
/// as changed by `--airframe`/`--gains`/`--duration`) and the session's
/// setpoint changes as `[[inputs]]`.
pub fn script_toml(
    mission_text: &str,
    mission: &Mission,
    inputs: &[(f64, SetpointCommand)],
    duration_s: Option<f64>,
) -> Result<String> {
    let mut table: toml::Table = mission_text.parse().context("re-reading the mission")?;
    match duration_s {
        Some(d) => table.insert("duration".into(), toml::Value::Float(d)),
        None => table.remove("duration"),
    };
    let controller = table
        .entry("controller")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(c) = controller {
        c.insert(
            "gains".into(),
            toml::Value::String(mission.gains.set.name().into()),
        );
    }
    let defaults = toml::Table::try_from(crate::params::Airframe::default())?;
    let flown = toml::Table::try_from(mission.airframe.clone())?;
    let diff: toml::Table = flown
        .into_iter()
        .filter(|(k, v)| defaults.get(k) != Some(v))
        .collect();
    if diff.is_empty() {
        table.remove("airframe");
    } else {
        table.insert("airframe".into(), toml::Value::Table(diff));
    }
    table.remove("inputs");
    let source = mission.source.as_str();
    let description = table
        .get("description")
        .and_then(|d| d.as_str())
        .unwrap_or("")
        .to_string();
    table.insert(
        "description".into(),
        toml::Value::String(format!(
            "Keyboard session recorded from {source}: {} setpoint change(s){}.\n{description}",
            inputs.len(),
            duration_s.map_or(String::new(), |d| format!(" in {d} s"))
        )),
    );
    let mut body = toml::to_string(&table).context("writing the script")?;
    // The inputs last, `t` and `command` first in each.
    body.push_str("\n# The session's setpoint changes, at the control steps they took effect.\n");
    for (t, c) in inputs {
        body.push_str("\n[[inputs]]\n");
        for (k, v) in input_fields(*t, c) {
            body.push_str(&format!("{k} = {v}\n"));
        }
    }
    Ok(format!(
        "# Recorded by `vskye-viz --keys --record-script` from {source}.\n\
         # Fly it again with `vskye-viz FILE.toml …`: same mission, same seed,\n\
         # the same setpoint changes at the same control steps ([[inputs]],\n\
         # t in s), hence the same trajectory.\n\n{body}"
    ))
}
