//! The sensor faults of a flight (`crate::faults`) applied to each sample
//! as a sensor delivers it, after its noise is drawn: the random streams
//! are those of the flight without the fault.

use super::{BaroSample, GnssFix, ImuSample, MagSample, PitotSample};
use crate::faults::{Effect, Fault, ImuSensor};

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
            if let Effect::MagDisturbance { heading_error_deg } = *e {
                // A field turned by −δ about down reads a heading δ clockwise.
                let turn = nalgebra::UnitQuaternion::from_axis_angle(
                    &nalgebra::Vector3::z_axis(),
                    -heading_error_deg.to_radians(),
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
            s.pressure_pa = super::baro::isa_pressure_pa(s.altitude_m, self.ground_pressure_pa);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::{Axis, Fault};
    use nalgebra::{UnitQuaternion, Vector3};

    fn fault(t_s: f64, duration_s: Option<f64>, effect: Effect) -> Fault {
        Fault {
            t_s,
            duration_s,
            effect,
        }
    }

    #[test]
    fn the_faults_use_the_sensors_tolerance_on_instants() {
        assert_eq!(crate::faults::TIME_EPS_S, super::super::TIME_EPS_S);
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
                    heading_error_deg: 30.0,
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
}
