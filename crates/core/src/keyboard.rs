//! The keyboard's meaning in flight (`vskye-viz --keys`): the key map,
//! what a key press does in each flight mode, and the replayable script of
//! a session. The terminal session itself (raw mode, the status line, the
//! event loop) is the binary's (`src/cli/keys.rs`); this part is the
//! library's so that the mapping and the script are tested without a
//! terminal.
//!
//! `--record-script FILE.toml` writes the mission that was flown with the
//! setpoint changes of the session (`Report::inputs`, the commands the
//! simulation applied) as `[[inputs]]`, at the control steps they took
//! effect: flying that file reproduces the trajectory.

use crate::mission::Mission;
use crate::setpoint::SetpointCommand;
use crate::sim::Report;
use crate::telemetry::Mode;

/// VTOL position nudge per key press (m).
pub(crate) const MOVE_STEP_M: f64 = 1.0;
/// Heading / bearing nudge per key press (deg).
pub(crate) const TURN_STEP_DEG: f64 = 10.0;
/// Fixed-wing altitude nudge per key press (m).
pub(crate) const ALTITUDE_STEP_M: f64 = 5.0;
/// Fixed-wing airspeed nudge per key press (m/s).
pub(crate) const AIRSPEED_STEP_M_S: f64 = 1.0;
/// The slowest speed factor of `[` (×1/16).
pub const MIN_SPEED: f64 = 1.0 / 16.0;
/// The fastest speed factor of `]` (×64).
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
    /// Send this setpoint command to the simulation.
    Command(SetpointCommand),
    /// Pause or resume the simulated clock.
    TogglePause,
    /// Double the speed factor.
    Faster,
    /// Halve the speed factor.
    Slower,
    /// Print the key map.
    Help,
    /// End the session (the recording is finished).
    Quit,
    /// The key means nothing here.
    None,
}

/// Whether the fixed-wing half of the key map applies in `mode`.
pub fn fixed_wing_keys(mode: Mode) -> bool {
    matches!(mode, Mode::FixedWing | Mode::Transition)
}

/// A key press, as the library sees it: the binary maps its terminal's
/// events onto these, so the map is tested without a terminal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Key {
    /// A printable character, without Ctrl.
    Char(char),
    /// A character with Ctrl held.
    Ctrl(char),
    /// The up arrow.
    Up,
    /// The down arrow.
    Down,
    /// The left arrow.
    Left,
    /// The right arrow.
    Right,
    /// Page Up.
    PageUp,
    /// Page Down.
    PageDown,
    /// Escape.
    Esc,
    /// Anything else.
    Other,
}

/// Maps a key press to its action in the given flight mode.
pub fn action_for(key: Key, mode: Mode) -> Action {
    use SetpointCommand as C;
    if let Key::Ctrl(c) = key {
        return match c {
            'c' | 'd' => Action::Quit,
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
    match key {
        Key::Up | Key::Char('w') => {
            if fw {
                Action::Command(C::Airspeed {
                    delta_m_s: AIRSPEED_STEP_M_S,
                })
            } else {
                mv(s, 0.0, 0.0)
            }
        }
        Key::Down | Key::Char('s') => {
            if fw {
                Action::Command(C::Airspeed {
                    delta_m_s: -AIRSPEED_STEP_M_S,
                })
            } else {
                mv(-s, 0.0, 0.0)
            }
        }
        Key::Right | Key::Char('d') => {
            if fw {
                turn(TURN_STEP_DEG)
            } else {
                mv(0.0, s, 0.0)
            }
        }
        Key::Left | Key::Char('a') => {
            if fw {
                turn(-TURN_STEP_DEG)
            } else {
                mv(0.0, -s, 0.0)
            }
        }
        Key::PageUp | Key::Char('r') => {
            if fw {
                Action::Command(C::Altitude {
                    delta_m: ALTITUDE_STEP_M,
                })
            } else {
                mv(0.0, 0.0, s)
            }
        }
        Key::PageDown | Key::Char('f') => {
            if fw {
                Action::Command(C::Altitude {
                    delta_m: -ALTITUDE_STEP_M,
                })
            } else {
                mv(0.0, 0.0, -s)
            }
        }
        Key::Char('.') | Key::Char('>') => turn(TURN_STEP_DEG),
        Key::Char(',') | Key::Char('<') => turn(-TURN_STEP_DEG),
        Key::Char('t') => Action::Command(C::Transition),
        Key::Char('b') => Action::Command(C::BackTransition),
        Key::Char('l') => Action::Command(C::Land),
        Key::Char(' ') | Key::Char('p') => Action::TogglePause,
        Key::Char(']') | Key::Char('+') | Key::Char('=') => Action::Faster,
        Key::Char('[') | Key::Char('-') => Action::Slower,
        Key::Char('?') | Key::Char('h') => Action::Help,
        Key::Char('q') | Key::Esc => Action::Quit,
        _ => Action::None,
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

/// Why a session's script could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ScriptError {
    /// The mission's own text did not parse again.
    #[error("re-reading the mission")]
    Parse(#[source] toml::de::Error),
    /// The edited mission did not serialise to TOML.
    #[error("writing the script")]
    Write(#[from] toml::ser::Error),
    /// The run's seed is above TOML's integer range.
    #[error("the seed {0} does not fit a TOML integer (at most 2^63 - 1)")]
    Seed(u64),
}

/// The mission that reproduces a session: the original text re-serialised
/// with the settings the run actually used (duration, gain set, airframe
/// and seed as changed by `--airframe`/`--gains`/`--duration`/`--seed`) and the session's
/// setpoint changes as `[[inputs]]`.
pub fn script_toml(
    mission_text: &str,
    mission: &Mission,
    inputs: &[(f64, SetpointCommand)],
    duration_s: Option<f64>,
) -> Result<String, ScriptError> {
    let mut table: toml::Table = mission_text.parse().map_err(ScriptError::Parse)?;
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
    // The seed flown (the mission's or `--seed`'s): the same air and sensor noise.
    table.insert(
        "seed".into(),
        toml::Value::Integer(
            i64::try_from(mission.seed).map_err(|_| ScriptError::Seed(mission.seed))?,
        ),
    );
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
    let mut body = toml::to_string(&table)?;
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
