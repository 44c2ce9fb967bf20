//! Live setpoint commands (keyboard, a script's `[[inputs]]`): applied at
//! a control-step boundary, they hand the aircraft to the user.

use super::{Simulation, FW_MAX_AIRSPEED_M_S, FW_MIN_ALTITUDE_M};
use crate::frames::wrap_pi;
use crate::mission::TransitionStrategy;
use crate::setpoint::SetpointCommand;
use crate::telemetry::{EventKind, Level, Mode};
use nalgebra::Vector3;
impl Simulation {
    /// Applies a live setpoint change from the next control step on.
    pub fn apply(&mut self, cmd: SetpointCommand) {
        if self.outcome.is_some() || self.mode == Mode::OpenLoop {
            return;
        }
        self.applied.push((self.step, cmd));
        if !self.manual {
            self.manual = true;
            self.emit(EventKind::Info {
                message: "user control: mission guidance suspended".into(),
            });
        }
        let vtol = self.supervisor.rotor_borne();
        // The user takes a land phase over: the VTOL cascade holds the
        // setpoint (a land command's descent goes on, moved by the user).
        if self.supervisor.landing() && !self.landing && cmd != SetpointCommand::Land {
            self.supervisor.take_cascade_back();
            self.set_mode(Mode::Vtol, "user control: landing abandoned");
        }
        let stall = self.mission.design_airframe.stall_speed_m_s();
        match cmd {
            SetpointCommand::Move {
                north_m,
                east_m,
                up_m,
            } if vtol => {
                self.refs.vtol.p_ned += Vector3::new(north_m, east_m, -up_m);
                self.refs.vtol.p_ned.z = self.refs.vtol.p_ned.z.min(0.0);
            }
            SetpointCommand::Move { up_m, .. } => {
                self.refs.fw.altitude_m = (self.refs.fw.altitude_m + up_m).max(FW_MIN_ALTITUDE_M);
            }
            SetpointCommand::Turn { delta_deg } if vtol => {
                self.refs.vtol.heading = wrap_pi(self.refs.vtol.heading + delta_deg.to_radians());
                self.guidance.heading = self.refs.vtol.heading;
            }
            SetpointCommand::Turn { delta_deg } => {
                self.refs.fw.bearing_rad =
                    wrap_pi(self.refs.fw.bearing_rad + delta_deg.to_radians());
            }
            SetpointCommand::Altitude { delta_m } if vtol => {
                self.refs.vtol.p_ned.z = (self.refs.vtol.p_ned.z - delta_m).min(0.0);
            }
            SetpointCommand::Altitude { delta_m } => {
                self.refs.fw.altitude_m =
                    (self.refs.fw.altitude_m + delta_m).max(FW_MIN_ALTITUDE_M);
            }
            SetpointCommand::Airspeed { delta_m_s } if !vtol => {
                self.refs.fw.airspeed_m_s =
                    (self.refs.fw.airspeed_m_s + delta_m_s).clamp(1.1 * stall, FW_MAX_AIRSPEED_M_S);
            }
            SetpointCommand::Transition
                if vtol
                    && !self.estimate_now().on_ground
                    && -self.seen_p_ned().z >= FW_MIN_ALTITUDE_M =>
            {
                let phase = self.phase;
                self.begin_transition(
                    phase,
                    TransitionStrategy::PitchUp,
                    None,
                    crate::mission::CRUISE_M_S,
                    self.mission.transition.reverse_at_pitch_deg,
                );
            }
            SetpointCommand::BackTransition if self.supervisor.fixed_wing() => {
                let phase = self.phase;
                self.begin_back_transition(phase);
            }
            SetpointCommand::Land if vtol => {
                self.guidance.carrot = self.refs.vtol.p_ned;
                self.phase_start_s = self.time();
                self.manual = false;
                self.landing = true;
                self.begin_landing("land command");
            }
            _ => {
                let why = match cmd {
                    SetpointCommand::Airspeed { .. } => {
                        "airspeed is a fixed-wing setpoint".to_string()
                    }
                    SetpointCommand::Transition => {
                        format!("transition needs VTOL flight at ≥ {FW_MIN_ALTITUDE_M} m")
                    }
                    SetpointCommand::BackTransition => {
                        "back-transition needs fixed-wing flight".to_string()
                    }
                    _ => "land from VTOL flight".to_string(),
                };
                self.emit_at(
                    Level::Warning,
                    EventKind::Info {
                        message: format!("`{}` ignored: {why}", cmd.describe()),
                    },
                );
                return;
            }
        }
        let d = cmd.describe();
        self.emit(EventKind::SetpointChange { description: d });
    }

    /// Commands applied so far, with the time they took effect (s).
    pub fn applied_inputs(&self) -> Vec<(f64, SetpointCommand)> {
        self.applied
            .iter()
            .map(|(k, c)| (*k as f64 * self.ts, *c))
            .collect()
    }
}
