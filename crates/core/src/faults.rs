//! Injected faults (issue 21, first layer): what a mission's `[[faults]]`
//! entries do to the sensors and the actuators, and when.
//!
//! A fault acts between the truth and what the autopilot sees: sensor
//! faults change the samples the sensors deliver (`sensors::faults`, after
//! their noise is drawn, so the noise streams — and every other sensor —
//! read as in the flight without the fault), actuator faults change the
//! command the plant receives after the controller has sent it
//! ([`ActuatorFaults`]), so the controller does not know. Nothing here
//! detects a fault or reacts to one.

use crate::rotors::Actuators;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Tolerance on instants (s), as the sensors' `TIME_EPS_S`: a fault due at
/// t is active from the first step or sample at t − this (times are sums
/// of steps).
pub const TIME_EPS_S: f64 = 1e-9;

/// The kinds of fault a mission can inject.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// No GNSS fix is delivered.
    GnssLoss,
    /// The pitot's reading freezes (or reads a fixed airspeed).
    PitotBlocked,
    /// The magnetometer's field is turned about the vertical.
    MagDisturbance,
    /// The barometric altitude jumps by a fixed amount.
    BaroStep,
    /// One gyro or accelerometer axis gains a constant bias.
    ImuBiasStep,
    /// One rotor gives a fraction of its thrust and torque.
    MotorDegraded,
    /// One rotor gives no thrust.
    MotorOut,
    /// One tilt servo stays where it is.
    ServoStuck,
    /// One tilt servo sits a fixed angle off its command.
    ServoOffset,
}

impl FaultKind {
    /// Every kind, in declaration order (the bit order of [`FaultSet`]).
    pub const ALL: [FaultKind; 9] = [
        FaultKind::GnssLoss,
        FaultKind::PitotBlocked,
        FaultKind::MagDisturbance,
        FaultKind::BaroStep,
        FaultKind::ImuBiasStep,
        FaultKind::MotorDegraded,
        FaultKind::MotorOut,
        FaultKind::ServoStuck,
        FaultKind::ServoOffset,
    ];

    /// The mission file's name of the kind.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::GnssLoss => "gnss_loss",
            FaultKind::PitotBlocked => "pitot_blocked",
            FaultKind::MagDisturbance => "mag_disturbance",
            FaultKind::BaroStep => "baro_step",
            FaultKind::ImuBiasStep => "imu_bias_step",
            FaultKind::MotorDegraded => "motor_degraded",
            FaultKind::MotorOut => "motor_out",
            FaultKind::ServoStuck => "servo_stuck",
            FaultKind::ServoOffset => "servo_offset",
        }
    }

    /// A fault of a sensor (needs `[sensors] enabled`), not of an actuator.
    pub fn is_sensor(self) -> bool {
        matches!(
            self,
            FaultKind::GnssLoss
                | FaultKind::PitotBlocked
                | FaultKind::MagDisturbance
                | FaultKind::BaroStep
                | FaultKind::ImuBiasStep
        )
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which rotor or tilt servo.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The right rotor (+Y_B) or its servo.
    Right,
    /// The left rotor (−Y_B) or its servo.
    Left,
}

/// Which inertial sensor of the IMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ImuSensor {
    /// The rate gyro (rad/s).
    Gyro,
    /// The accelerometer (m/s²).
    Accel,
}

/// A body axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// X_B, the nose.
    X,
    /// Y_B, the right wing.
    Y,
    /// Z_B.
    Z,
}

impl Axis {
    /// 0, 1, 2 for x, y, z.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// What a fault does, with its checked parameters in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Effect {
    /// No fix is delivered.
    GnssLoss,
    /// The dynamic pressure holds the last reading before the fault, or
    /// reads a fixed airspeed.
    PitotBlocked {
        /// The airspeed read (m/s) at the estimator's density; `None`:
        /// the reading freezes.
        airspeed_m_s: Option<f64>,
    },
    /// The field is turned about the vertical.
    MagDisturbance {
        /// A heading from the field reads this much clockwise of the
        /// truth (degrees, as written: the log shows it unrounded).
        heading_error_deg: f64,
    },
    /// The barometric altitude jumps.
    BaroStep {
        /// Added to the altitude read (m).
        altitude_m: f64,
    },
    /// A constant bias on one IMU axis.
    ImuBiasStep {
        /// The gyro or the accelerometer.
        sensor: ImuSensor,
        /// The body axis.
        axis: Axis,
        /// Added to that axis (rad/s or m/s²).
        value: f64,
    },
    /// The rotor's throttle, hence its thrust and reaction torque (both
    /// linear in it), scaled.
    MotorDegraded {
        /// The rotor.
        side: Side,
        /// The fraction of the commanded throttle delivered, 0 to 1.
        fraction: f64,
    },
    /// The rotor's throttle is 0.
    MotorOut {
        /// The rotor.
        side: Side,
    },
    /// The tilt servo holds the tilt it had reached when the fault began.
    ServoStuck {
        /// The servo.
        side: Side,
    },
    /// The tilt servo sits off its command.
    ServoOffset {
        /// The servo.
        side: Side,
        /// Added to the commanded tilt (degrees, as written).
        offset_deg: f64,
    },
}

impl Effect {
    /// Its kind.
    pub fn kind(&self) -> FaultKind {
        match self {
            Effect::GnssLoss => FaultKind::GnssLoss,
            Effect::PitotBlocked { .. } => FaultKind::PitotBlocked,
            Effect::MagDisturbance { .. } => FaultKind::MagDisturbance,
            Effect::BaroStep { .. } => FaultKind::BaroStep,
            Effect::ImuBiasStep { .. } => FaultKind::ImuBiasStep,
            Effect::MotorDegraded { .. } => FaultKind::MotorDegraded,
            Effect::MotorOut { .. } => FaultKind::MotorOut,
            Effect::ServoStuck { .. } => FaultKind::ServoStuck,
            Effect::ServoOffset { .. } => FaultKind::ServoOffset,
        }
    }

    fn side(&self) -> Option<Side> {
        match *self {
            Effect::MotorDegraded { side, .. }
            | Effect::MotorOut { side }
            | Effect::ServoStuck { side }
            | Effect::ServoOffset { side, .. } => Some(side),
            _ => None,
        }
    }
}

/// A checked `[[faults]]` entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// When it begins (s).
    pub t_s: f64,
    /// How long it lasts (s); `None`: to the end of the flight.
    pub duration_s: Option<f64>,
    /// What it does.
    pub effect: Effect,
}

impl Fault {
    /// Active at `t_s`: from its start (inclusive) to its end (exclusive),
    /// with the sensors' tolerance on instants (times are sums of steps).
    pub fn active(&self, t_s: f64) -> bool {
        t_s + TIME_EPS_S >= self.t_s
            && self
                .duration_s
                .is_none_or(|d| t_s + TIME_EPS_S < self.t_s + d)
    }

    /// What the event log says about it.
    pub fn info(&self) -> FaultInfo {
        let (sensor, axis, value) = match self.effect {
            Effect::GnssLoss | Effect::MotorOut { .. } | Effect::ServoStuck { .. } => {
                (None, None, None)
            }
            Effect::PitotBlocked { airspeed_m_s } => (None, None, airspeed_m_s),
            Effect::MagDisturbance { heading_error_deg } => (None, None, Some(heading_error_deg)),
            Effect::BaroStep { altitude_m } => (None, None, Some(altitude_m)),
            Effect::ImuBiasStep {
                sensor,
                axis,
                value,
            } => (Some(sensor), Some(axis), Some(value)),
            Effect::MotorDegraded { fraction, .. } => (None, None, Some(fraction)),
            Effect::ServoOffset { offset_deg, .. } => (None, None, Some(offset_deg)),
        };
        FaultInfo {
            kind: self.effect.kind(),
            side: self.effect.side(),
            sensor,
            axis,
            value,
        }
    }
}

/// A fault as the event log names it: its kind, where, and its value in
/// the mission file's units (degrees for angles).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FaultInfo {
    /// The kind.
    pub kind: FaultKind,
    /// The rotor or servo, for actuator faults.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub side: Option<Side>,
    /// The IMU sensor, for `imu_bias_step`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor: Option<ImuSensor>,
    /// The axis, for `imu_bias_step`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axis: Option<Axis>,
    /// The entry's `value`, when it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
}

impl fmt::Display for FaultInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.kind)?;
        if let Some(s) = self.side {
            write!(f, " {}", if s == Side::Right { "right" } else { "left" })?;
        }
        if let (Some(s), Some(a)) = (self.sensor, self.axis) {
            let s = if s == ImuSensor::Gyro {
                "gyro"
            } else {
                "accel"
            };
            let a = ["x", "y", "z"][a.index()];
            write!(f, " {s} {a}")?;
        }
        if let Some(v) = self.value {
            write!(f, " {v}")?;
        }
        Ok(())
    }
}

/// The kinds of fault active at one instant, one bit per kind in
/// [`FaultKind::ALL`] order (the sample's record: cheap to copy and log).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize)]
pub struct FaultSet(pub u16);

impl FaultSet {
    /// The set with `kind` added.
    pub fn with(self, kind: FaultKind) -> Self {
        Self(self.0 | 1 << kind as u16)
    }

    /// `kind` is in the set.
    pub fn contains(self, kind: FaultKind) -> bool {
        self.0 & (1 << kind as u16) != 0
    }

    /// No fault active.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The kinds in the set, in [`FaultKind::ALL`] order.
    pub fn kinds(self) -> impl Iterator<Item = FaultKind> {
        FaultKind::ALL
            .into_iter()
            .filter(move |k| self.contains(*k))
    }
}

impl fmt::Display for FaultSet {
    /// The kinds joined by `+` (empty for none), as in the CSV.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, k) in self.kinds().enumerate() {
            if i > 0 {
                f.write_str("+")?;
            }
            f.write_str(k.name())?;
        }
        Ok(())
    }
}

/// The actuator faults of a flight, applied to the command the plant
/// receives at each control step.
#[derive(Debug, Clone, Default)]
pub struct ActuatorFaults {
    faults: Vec<Fault>,
    /// The tilt a stuck servo holds (rad): right, left.
    stuck_rad: [Option<f64>; 2],
}

impl ActuatorFaults {
    /// The actuator faults among `faults`.
    pub fn new(faults: &[Fault]) -> Self {
        Self {
            faults: faults
                .iter()
                .filter(|f| !f.effect.kind().is_sensor())
                .copied()
                .collect(),
            stuck_rad: [None; 2],
        }
    }

    /// No actuator fault in the flight.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// The command `cmd` (clamped) as the faults active at `t_s` deliver
    /// it; `actual` is where the actuators are now (a servo that sticks
    /// holds that tilt). Offsets are clamped to the servo range again by
    /// the plant.
    pub fn apply(&mut self, t_s: f64, cmd: &Actuators, actual: &Actuators) -> Actuators {
        let mut out = *cmd;
        let mut stuck = [false; 2];
        for f in self.faults.iter().filter(|f| f.active(t_s)) {
            match f.effect {
                Effect::MotorDegraded { side, fraction } => *delta(&mut out, side) *= fraction,
                Effect::MotorOut { side } => *delta(&mut out, side) = 0.0,
                Effect::ServoOffset { side, offset_deg } => {
                    *lambda(&mut out, side) += offset_deg.to_radians()
                }
                Effect::ServoStuck { side } => stuck[side as usize] = true,
                _ => {}
            }
        }
        for side in [Side::Right, Side::Left] {
            let i = side as usize;
            if stuck[i] {
                let mut now = *actual;
                let held = *self.stuck_rad[i].get_or_insert(*lambda(&mut now, side));
                *lambda(&mut out, side) = held;
            } else {
                self.stuck_rad[i] = None;
            }
        }
        out
    }
}

fn delta(a: &mut Actuators, side: Side) -> &mut f64 {
    match side {
        Side::Right => &mut a.delta_r,
        Side::Left => &mut a.delta_l,
    }
}

fn lambda(a: &mut Actuators, side: Side) -> &mut f64 {
    match side {
        Side::Right => &mut a.lambda_r,
        Side::Left => &mut a.lambda_l,
    }
}

/// The faults' start and end as the flight passes them, for the event
/// log and the samples.
#[derive(Debug, Clone, Default)]
pub struct FaultLog {
    faults: Vec<Fault>,
    active: Vec<bool>,
}

impl FaultLog {
    /// Every fault of the flight, none active yet.
    pub fn new(faults: &[Fault]) -> Self {
        Self {
            faults: faults.to_vec(),
            active: vec![false; faults.len()],
        }
    }

    /// The faults that began (`true`) or cleared (`false`) since the last
    /// call, at `t_s`, in mission order, and the kinds active now.
    pub fn update(&mut self, t_s: f64) -> (Vec<(FaultInfo, bool)>, FaultSet) {
        let mut changes = Vec::new();
        let mut set = FaultSet::default();
        for (f, was) in self.faults.iter().zip(self.active.iter_mut()) {
            let now = f.active(t_s);
            if now != *was {
                changes.push((f.info(), now));
                *was = now;
            }
            if now {
                set = set.with(f.effect.kind());
            }
        }
        (changes, set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn fault(t_s: f64, duration_s: Option<f64>, effect: Effect) -> Fault {
        Fault {
            t_s,
            duration_s,
            effect,
        }
    }

    #[test]
    fn a_fault_is_active_from_its_start_to_its_end() {
        let f = fault(5.0, Some(2.0), Effect::GnssLoss);
        assert!(!f.active(4.99));
        assert!(f.active(5.0));
        assert!(f.active(6.99));
        assert!(!f.active(7.0));
        assert!(fault(5.0, None, Effect::GnssLoss).active(1e6));
    }

    #[test]
    fn motor_and_servo_faults_change_only_their_side() {
        let mut faults = ActuatorFaults::new(&[
            fault(
                1.0,
                None,
                Effect::MotorDegraded {
                    side: Side::Right,
                    fraction: 0.7,
                },
            ),
            fault(1.0, Some(1.0), Effect::MotorOut { side: Side::Left }),
            fault(1.0, None, Effect::ServoStuck { side: Side::Right }),
            fault(
                1.0,
                None,
                Effect::ServoOffset {
                    side: Side::Left,
                    offset_deg: 5.0,
                },
            ),
        ]);
        let cmd = Actuators {
            delta_r: -0.4,
            delta_l: -0.5,
            lambda_r: 0.2,
            lambda_l: -0.3,
        };
        let actual = Actuators {
            lambda_r: 0.05,
            ..cmd
        };
        assert_eq!(faults.apply(0.5, &cmd, &actual), cmd);
        let out = faults.apply(1.0, &cmd, &actual);
        assert_eq!(out.delta_r, -0.4 * 0.7);
        assert_eq!(out.delta_l, 0.0);
        assert_eq!(out.lambda_r, 0.05);
        assert_eq!(out.lambda_l, -0.3 + 5f64.to_radians());
        // The stuck servo keeps the tilt of its onset, not the one now.
        let moved = Actuators {
            lambda_r: 0.3,
            ..actual
        };
        let out = faults.apply(2.5, &cmd, &moved);
        assert_eq!(out.lambda_r, 0.05);
        assert_eq!(out.delta_l, -0.5, "the motor-out ended at 2 s");
    }

    #[test]
    fn a_degraded_motor_gives_its_fraction_of_thrust_and_reaction_torque() {
        use crate::rotors::RotorLoads;
        let af = crate::params::Airframe::default();
        let mut faults = ActuatorFaults::new(&[fault(
            0.0,
            None,
            Effect::MotorDegraded {
                side: Side::Right,
                fraction: 0.7,
            },
        )]);
        // The left rotor idle: every load below is the right rotor's.
        let cmd = Actuators {
            delta_r: -0.45,
            delta_l: 0.0,
            lambda_r: 0.3,
            lambda_l: 0.0,
        };
        let clean = RotorLoads::new(&af, &cmd);
        let weak = RotorLoads::new(&af, &faults.apply(0.0, &cmd, &cmd));
        let close = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() <= 1e-15 * b.norm();
        assert!(close(weak.thrust_r_body, 0.7 * clean.thrust_r_body));
        assert!(close(weak.force_body, 0.7 * clean.force_body));
        // Thrust moment and reaction torque together.
        assert!(close(weak.moment_body, 0.7 * clean.moment_body));
        assert_eq!(weak.thrust_axial_n[0], af.k_thrust_n * (0.7 * -0.45));
    }

    #[test]
    fn the_log_reports_each_start_and_end_once() {
        let mut log = FaultLog::new(&[fault(1.0, Some(1.0), Effect::GnssLoss)]);
        assert!(log.update(0.5).0.is_empty());
        let (c, set) = log.update(1.0);
        assert_eq!(c.len(), 1);
        assert!(c[0].1);
        assert_eq!(set.to_string(), "gnss_loss");
        assert!(log.update(1.5).0.is_empty());
        let (c, set) = log.update(2.0);
        assert!(!c[0].1);
        assert!(set.is_empty());
    }
}
