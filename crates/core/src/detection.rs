//! What the autopilot detected and the failsafe it took (issue 21): the
//! names the event log and the report use. Apart from
//! `autopilot::failsafe`, which detects, so that the telemetry can name
//! them without depending on the autopilot.

use crate::faults::Side;
use serde::Serialize;
use std::fmt;

/// What the autopilot noticed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Detected {
    /// No GNSS fix for `gnss_timeout_s`.
    GnssLost,
    /// The pitot reading is frozen or disagrees with the ground speed and
    /// the wind estimate.
    PitotBlocked,
    /// The field's heading disagrees with the gyro-propagated heading.
    MagDisturbance,
    /// The baro altitude jumped (against its own last sample and the
    /// vertical speed, or slowly against the GNSS altitude).
    BaroStep,
    /// A rotor gives less thrust than commanded.
    WeakMotor,
    /// A rotor gives no thrust.
    MotorOut,
    /// A tilt servo sits off its command (found from its reported
    /// position).
    ServoFault,
    /// A tilt servo does not move (found from its reported position).
    ServoStuck,
}

impl Detected {
    /// The event log's name.
    pub fn name(self) -> &'static str {
        match self {
            Detected::GnssLost => "gnss_lost",
            Detected::PitotBlocked => "pitot_blocked",
            Detected::MagDisturbance => "mag_disturbance",
            Detected::BaroStep => "baro_step",
            Detected::WeakMotor => "weak_motor",
            Detected::MotorOut => "motor_out",
            Detected::ServoFault => "servo_fault",
            Detected::ServoStuck => "servo_stuck",
        }
    }
}

/// What the autopilot does about it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Failsafe {
    /// Rotor-borne without GNSS: attitude and baro altitude held, the
    /// position loop on the inertial dead reckoning.
    HoldOnBaro,
    /// Wing-borne without GNSS: position from airspeed, heading and the
    /// last wind estimate.
    DeadReckon,
    /// Head home (the mission's last fixed-wing waypoint) on the dead
    /// reckoning.
    Return,
    /// Land where it is.
    Land,
    /// Airspeed from the ground velocity less the wind estimate.
    SyntheticAirspeed,
    /// The magnetometer is not fused; heading on the gyros (and GNSS).
    MagIgnored,
    /// The sensor's step is taken off its later readings.
    Rebias,
    /// The weak rotor's command is scaled up by the missing fraction, or
    /// the offset servo's shifted by its offset; the mission goes on.
    Compensate,
    /// Compensated, and too little margin for the mission: land.
    CompensateAndLand,
    /// Both motors cut: nothing can hold a bi-rotor's attitude on one.
    CutMotors,
    /// One servo stuck: the other flies the collective tilt (rotor-borne)
    /// or the differential tilt (wing-borne).
    OneServo,
    /// One servo, rotor-borne: and land where it is.
    OneServoLand,
    /// The loops fly on; nothing else to do.
    FlyOn,
    /// The fault is gone: the mission resumes.
    Resume,
}

impl Failsafe {
    /// The event log's name.
    pub fn name(self) -> &'static str {
        match self {
            Failsafe::HoldOnBaro => "hold_on_baro",
            Failsafe::DeadReckon => "dead_reckon",
            Failsafe::Return => "return",
            Failsafe::Land => "land",
            Failsafe::SyntheticAirspeed => "synthetic_airspeed",
            Failsafe::MagIgnored => "mag_ignored",
            Failsafe::Rebias => "rebias",
            Failsafe::Compensate => "compensate",
            Failsafe::CompensateAndLand => "compensate_and_land",
            Failsafe::CutMotors => "cut_motors",
            Failsafe::OneServo => "one_servo",
            Failsafe::OneServoLand => "one_servo_land",
            Failsafe::FlyOn => "fly_on",
            Failsafe::Resume => "resume",
        }
    }
}

/// One detection for the event log: what, where, its measured size, the
/// failsafe taken, and whether it is the end of the fault.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Detection {
    /// What was noticed.
    pub detected: Detected,
    /// The rotor or servo, for actuator faults.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub side: Option<Side>,
    /// The measured size: thrust fraction, innovation (m/s, °, m), tilt
    /// difference (°).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// The failsafe taken.
    pub failsafe: Failsafe,
    /// The fault is no longer seen (e.g. fixes again).
    pub cleared: bool,
}

impl Detection {
    /// A detection of `detected` with `failsafe`.
    pub fn new(detected: Detected, failsafe: Failsafe) -> Self {
        Self {
            detected,
            side: None,
            value: None,
            failsafe,
            cleared: false,
        }
    }
}

impl fmt::Display for Detection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.detected.name())?;
        if let Some(s) = self.side {
            f.write_str(if s == Side::Right { " right" } else { " left" })?;
        }
        if let Some(v) = self.value {
            write!(f, " {v:.3}")?;
        }
        if self.cleared {
            f.write_str(" cleared")?;
        }
        write!(f, " → {}", self.failsafe.name())
    }
}
