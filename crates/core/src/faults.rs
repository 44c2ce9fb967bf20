//! Injected faults (issue 21, first layer): what a mission's `[[faults]]`
//! entries do to the sensors and the actuators, and when.
//!
//! A fault acts between the truth and what the autopilot sees: sensor
//! faults change the samples the sensors deliver (after their noise is
//! drawn, so the noise streams — and every other sensor — read as in the
//! flight without the fault), actuator faults change the command the
//! plant receives after the controller has sent it, so the controller
//! does not know. Nothing here detects a fault or reacts to one.

use crate::rotors::Actuators;
use crate::sensors::{BaroSample, GnssFix, ImuSample, MagSample, PitotSample, TIME_EPS_S};
use serde::{Deserialize, Serialize};
use std::fmt;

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
    fn index(self) -> usize {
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
        /// truth (rad).
        heading_error_rad: f64,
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
        /// Added to the commanded tilt (rad).
        offset_rad: f64,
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
            Effect::MagDisturbance { heading_error_rad } => {
                (None, None, Some(heading_error_rad.to_degrees()))
            }
            Effect::BaroStep { altitude_m } => (None, None, Some(altitude_m)),
            Effect::ImuBiasStep {
                sensor,
                axis,
                value,
            } => (Some(sensor), Some(axis), Some(value)),
            Effect::MotorDegraded { fraction, .. } => (None, None, Some(fraction)),
            Effect::ServoOffset { offset_rad, .. } => (None, None, Some(offset_rad.to_degrees())),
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

/// The sensor faults of a flight, applied to each sample as a sensor
/// delivers it.
#[derive(Debug, Clone, Default)]
pub struct SensorFaults {
    faults: Vec<Fault>,
    /// Density (kg/m³) that turns a blocked pitot's airspeed into the
    /// dynamic pressure the estimator reads back as that airspeed.
    rho_kg_m3: f64,
    /// Barometer's reference pressure (Pa), for the stepped pressure.
    ground_pressure_pa: f64,
    /// The last pitot reading no blockage touched (Pa).
    pitot_last_pa: Option<f64>,
    /// The reading a freezing blockage holds (Pa), while it lasts.
    pitot_held_pa: Option<f64>,
}

impl SensorFaults {
    /// The sensor faults among `faults`; `rho_kg_m3` is the density the
    /// estimator turns the dynamic pressure into airspeed with,
    /// `ground_pressure_pa` the barometer's reference.
    pub fn new(faults: &[Fault], rho_kg_m3: f64, ground_pressure_pa: f64) -> Self {
        Self {
            faults: faults
                .iter()
                .filter(|f| f.effect.kind().is_sensor())
                .copied()
                .collect(),
            rho_kg_m3,
            ground_pressure_pa,
            pitot_last_pa: None,
            pitot_held_pa: None,
        }
    }

    /// No sensor fault in the flight: the suite skips every call.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    fn active(&self, t_s: f64) -> impl Iterator<Item = &Effect> {
        self.faults
            .iter()
            .filter(move |f| f.active(t_s))
            .map(|f| &f.effect)
    }

    /// An IMU sample with the bias steps active at its instant.
    pub fn imu(&self, s: &mut ImuSample) {
        for e in self.active(s.t_s) {
            if let Effect::ImuBiasStep {
                sensor,
                axis,
                value,
            } = *e
            {
                match sensor {
                    ImuSensor::Gyro => s.gyro_rad_s[axis.index()] += value,
                    ImuSensor::Accel => s.accel_m_s2[axis.index()] += value,
                }
            }
        }
    }

    /// A magnetometer sample with the disturbances active, the field
    /// turned about the vertical through the true attitude `q`.
    pub fn mag(&self, s: &mut MagSample, q: &nalgebra::UnitQuaternion<f64>) {
        for e in self.active(s.t_s) {
            if let Effect::MagDisturbance { heading_error_rad } = *e {
                // A field turned by −δ about down reads a heading δ clockwise.
                let turn = nalgebra::UnitQuaternion::from_axis_angle(
                    &nalgebra::Vector3::z_axis(),
                    -heading_error_rad,
                );
                s.field_body_ut = q.inverse_transform_vector(&(turn * (q * s.field_body_ut)));
            }
        }
    }

    /// A barometer sample with the steps active: the altitude exactly
    /// `value` higher, the pressure the ISA one at that altitude.
    pub fn baro(&self, s: &mut BaroSample) {
        let step: f64 = self
            .active(s.t_s)
            .filter_map(|e| match *e {
                Effect::BaroStep { altitude_m } => Some(altitude_m),
                _ => None,
            })
            .sum();
        if step != 0.0 {
            s.altitude_m += step;
            s.pressure_pa =
                crate::sensors::baro::isa_pressure_pa(s.altitude_m, self.ground_pressure_pa);
        }
    }

    /// A fix, or none while the GNSS is lost (by the instant it would be
    /// delivered).
    pub fn gnss(&self, fix: GnssFix) -> Option<GnssFix> {
        let lost = self.active(fix.t_s).any(|e| matches!(e, Effect::GnssLoss));
        (!lost).then_some(fix)
    }

    /// A pitot sample with a blockage: a freezing one holds the last
    /// reading before it (this one's, if none came before), a fixed one
    /// reads its airspeed.
    pub fn pitot(&mut self, s: &mut PitotSample) {
        let blocked = self.active(s.t_s).find_map(|e| match *e {
            Effect::PitotBlocked { airspeed_m_s } => Some(airspeed_m_s),
            _ => None,
        });
        match blocked {
            None => {
                self.pitot_held_pa = None;
                self.pitot_last_pa = Some(s.dp_pa);
            }
            Some(Some(v)) => s.dp_pa = 0.5 * self.rho_kg_m3 * v * v,
            Some(None) => {
                let held = *self
                    .pitot_held_pa
                    .get_or_insert(self.pitot_last_pa.unwrap_or(s.dp_pa));
                s.dp_pa = held;
            }
        }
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
                Effect::ServoOffset { side, offset_rad } => *lambda(&mut out, side) += offset_rad,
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
    use nalgebra::{UnitQuaternion, Vector3};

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
    fn baro_step_adds_exactly_its_value_while_active() {
        let faults = SensorFaults::new(
            &[fault(1.0, Some(1.0), Effect::BaroStep { altitude_m: 3.5 })],
            1.225,
            101_325.0,
        );
        for (t, step) in [(0.5, 0.0), (1.0, 3.5), (1.9, 3.5), (2.0, 0.0)] {
            let mut s = BaroSample {
                t_s: t,
                pressure_pa: 100_000.0,
                altitude_m: 12.25,
            };
            faults.baro(&mut s);
            assert_eq!(s.altitude_m, 12.25 + step, "t = {t}");
        }
    }

    #[test]
    fn imu_bias_step_adds_to_its_axis_only() {
        let faults = SensorFaults::new(
            &[
                fault(
                    0.0,
                    None,
                    Effect::ImuBiasStep {
                        sensor: ImuSensor::Gyro,
                        axis: Axis::Y,
                        value: 0.05,
                    },
                ),
                fault(
                    0.0,
                    Some(1.0),
                    Effect::ImuBiasStep {
                        sensor: ImuSensor::Accel,
                        axis: Axis::Z,
                        value: -0.4,
                    },
                ),
            ],
            1.225,
            101_325.0,
        );
        let clean = ImuSample {
            t_s: 0.5,
            dt_s: 0.02,
            gyro_rad_s: Vector3::new(0.1, 0.2, 0.3),
            accel_m_s2: Vector3::new(-9.81, 0.1, 0.2),
        };
        let mut s = clean;
        faults.imu(&mut s);
        assert_eq!(s.gyro_rad_s, Vector3::new(0.1, 0.2 + 0.05, 0.3));
        assert_eq!(s.accel_m_s2, Vector3::new(-9.81, 0.1, 0.2 - 0.4));
        let mut later = ImuSample { t_s: 1.5, ..clean };
        faults.imu(&mut later);
        assert_eq!(later.accel_m_s2, clean.accel_m_s2);
    }

    #[test]
    fn mag_disturbance_turns_the_heading_by_its_value() {
        let faults = SensorFaults::new(
            &[fault(
                0.0,
                None,
                Effect::MagDisturbance {
                    heading_error_rad: 30f64.to_radians(),
                },
            )],
            1.225,
            101_325.0,
        );
        let q = UnitQuaternion::from_euler_angles(0.1, -0.3, 1.0);
        let field_ned = Vector3::new(20.0, 1.0, 45.0);
        let mut s = MagSample {
            t_s: 1.0,
            field_body_ut: q.inverse_transform_vector(&field_ned),
        };
        faults.mag(&mut s, &q);
        let seen = q * s.field_body_ut;
        let turned = field_ned.y.atan2(field_ned.x) - seen.y.atan2(seen.x);
        assert!((turned - 30f64.to_radians()).abs() < 1e-12, "{turned}");
        assert!((seen.z - field_ned.z).abs() < 1e-12);
    }

    #[test]
    fn gnss_loss_drops_the_fixes_it_covers() {
        let faults = SensorFaults::new(&[fault(2.0, Some(1.0), Effect::GnssLoss)], 1.225, 0.0);
        let fix = |t_s| GnssFix {
            t_s,
            t_meas_s: t_s,
            p_ned: Vector3::zeros(),
            v_ned: Vector3::zeros(),
            eph_m: 1.0,
            epv_m: 1.0,
        };
        assert!(faults.gnss(fix(1.8)).is_some());
        assert!(faults.gnss(fix(2.0)).is_none());
        assert!(faults.gnss(fix(2.8)).is_none());
        assert!(faults.gnss(fix(3.0)).is_some());
    }

    #[test]
    fn a_blocked_pitot_holds_its_last_reading_or_reads_its_value() {
        let mut faults = SensorFaults::new(
            &[
                fault(1.0, Some(1.0), Effect::PitotBlocked { airspeed_m_s: None }),
                fault(
                    3.0,
                    None,
                    Effect::PitotBlocked {
                        airspeed_m_s: Some(12.0),
                    },
                ),
            ],
            1.2,
            0.0,
        );
        let mut read = |t_s, dp_pa| {
            let mut s = PitotSample { t_s, dp_pa };
            faults.pitot(&mut s);
            s.dp_pa
        };
        assert_eq!(read(0.9, 100.0), 100.0);
        assert_eq!(read(1.0, 120.0), 100.0);
        assert_eq!(read(1.5, 140.0), 100.0);
        assert_eq!(read(2.0, 150.0), 150.0);
        let fixed = read(3.0, 150.0);
        let s = PitotSample {
            t_s: 3.0,
            dp_pa: fixed,
        };
        assert!((s.airspeed_m_s(1.2) - 12.0).abs() < 1e-12);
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
                    offset_rad: 0.1,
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
        assert_eq!(out.lambda_l, -0.3 + 0.1);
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
