//! Live setpoint changes: the one type the keyboard makes, a mission's
//! `[[inputs]]` are read into, the simulation applies and a recorded script
//! writes back. Serde is the only mapping between the TOML/JSON form
//! (`command = "turn"`, `delta_deg = 10.0`) and the value.

use serde::{Deserialize, Serialize};

/// A live setpoint change (keyboard, or a recorded script's `[[inputs]]`).
/// Applied at a control-step boundary, so a recorded session replays
/// exactly. Any nudge hands the aircraft to the user: the mission's phase
/// guidance is suspended and the nudged setpoint is held. Fields left out
/// of an input are 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "command", rename_all = "snake_case")]
pub enum SetpointCommand {
    /// Move the VTOL position setpoint (m).
    Move {
        /// North (m; negative: south).
        #[serde(default)]
        north_m: f64,
        /// East (m; negative: west).
        #[serde(default)]
        east_m: f64,
        /// Up (m; negative: down).
        #[serde(default)]
        up_m: f64,
    },
    /// Turn the hover heading (deg), or the bearing in fixed wing.
    Turn {
        /// Clockwise seen from above (deg).
        #[serde(default)]
        delta_deg: f64,
    },
    /// Change the fixed-wing altitude setpoint (m).
    Altitude {
        /// Up (m).
        #[serde(default)]
        delta_m: f64,
    },
    /// Change the fixed-wing airspeed setpoint (m/s).
    Airspeed {
        /// Faster (m/s).
        #[serde(default)]
        delta_m_s: f64,
    },
    /// Start the transition to fixed wing.
    Transition,
    /// Start the back-transition to hover.
    BackTransition,
    /// Descend and land where the aircraft is.
    Land,
}

impl SetpointCommand {
    /// The command in words, for the event log and the status line.
    pub fn describe(&self) -> String {
        match self {
            SetpointCommand::Move {
                north_m,
                east_m,
                up_m,
            } => format!("move N {north_m:+} m, E {east_m:+} m, up {up_m:+} m"),
            SetpointCommand::Turn { delta_deg } => format!("turn {delta_deg:+}°"),
            SetpointCommand::Altitude { delta_m } => format!("altitude {delta_m:+} m"),
            SetpointCommand::Airspeed { delta_m_s } => format!("airspeed {delta_m_s:+} m/s"),
            SetpointCommand::Transition => "transition to fixed wing".into(),
            SetpointCommand::BackTransition => "back-transition to hover".into(),
            SetpointCommand::Land => "land".into(),
        }
    }

    /// The command as a TOML table: `command` and every field, as serde
    /// writes it.
    pub(crate) fn to_table(self) -> toml::Table {
        toml::Table::try_from(self).expect("a setpoint command is a flat table of numbers")
    }

    /// The `command = "…"` name.
    pub fn name(&self) -> String {
        match self.to_table().get("command") {
            Some(toml::Value::String(s)) => s.clone(),
            _ => unreachable!("serde writes the tag"),
        }
    }

    /// The field names this command takes (besides `command`).
    pub fn fields(&self) -> Vec<String> {
        self.to_table()
            .into_iter()
            .map(|(k, _)| k)
            .filter(|k| k != "command")
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_command_round_trips_through_toml_and_missing_fields_are_zero() {
        let all = [
            SetpointCommand::Move {
                north_m: 1.5,
                east_m: -2.0,
                up_m: 0.25,
            },
            SetpointCommand::Turn { delta_deg: -15.0 },
            SetpointCommand::Altitude { delta_m: 5.0 },
            SetpointCommand::Airspeed { delta_m_s: 1.0 },
            SetpointCommand::Transition,
            SetpointCommand::BackTransition,
            SetpointCommand::Land,
        ];
        for c in all {
            let back: SetpointCommand = toml::Value::Table(c.to_table()).try_into().unwrap();
            assert_eq!(back, c);
        }
        let m: SetpointCommand = toml::from_str("command = \"move\"\nup_m = 2.0").unwrap();
        assert_eq!(
            m,
            SetpointCommand::Move {
                north_m: 0.0,
                east_m: 0.0,
                up_m: 2.0
            }
        );
        assert_eq!(m.name(), "move");
        assert_eq!(m.fields(), ["east_m", "north_m", "up_m"]);
        assert_eq!(SetpointCommand::BackTransition.name(), "back_transition");
        assert!(SetpointCommand::Land.fields().is_empty());
    }
}
