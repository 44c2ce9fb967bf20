//! What the controllers know of the aircraft: the estimate. Every flight
//! controller reads this, never the plant's `State`, so an estimator
//! (sensors issue) can stand in for the truth at one place in the
//! simulation (`Simulation::estimate`). Without sensors it is the true
//! state with the air data a perfect pitot/vane system would give.

use crate::aerodynamics::AeroState;
use crate::dynamics::{Plant, State};
use crate::frames::{euler_from_quat, vertical_from_quat, Euler, VerticalEuler};
use nalgebra::{UnitQuaternion, Vector3};

/// Estimated attitude, motion and air data at one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Attitude, body (FRD) → NED.
    pub q: UnitQuaternion<f64>,
    /// `q` as 3-2-1 Euler angles and as the paper's vertical Euler angles
    /// (each singular where the other is not).
    pub euler: Euler,
    /// The paper's vertical Euler angles of `q`.
    pub vertical: VerticalEuler,
    /// Position and velocity (m, m/s, NED; origin the take-off point).
    pub p_ned: Vector3<f64>,
    /// Velocity (m/s, NED).
    pub v_ned: Vector3<f64>,
    /// The velocity in body axes (m/s, FRD): `q⁻¹ v_ned`.
    pub v_body: Vector3<f64>,
    /// Body rates (rad/s, FRD), as a gyro measures them.
    pub w_body: Vector3<f64>,
    /// Air data: airspeed (m/s), angle of attack and sideslip (rad). On
    /// sensors: the pitot's airspeed, the synthetic α of
    /// `estimator::flow` where wing-borne on a valid pitot (else, and the
    /// sideslip always, the ground velocity's flow angles).
    pub airspeed_m_s: f64,
    /// Angle of attack (rad).
    pub alpha_rad: f64,
    /// Sideslip (rad).
    pub sideslip_rad: f64,
    /// The airspeed is measured (a valid pitot reading, or the truth);
    /// false when it is the still-air fallback of a tail-sitter in hover
    /// or at a high flow angle: nothing that needs the true airspeed
    /// (transition hand-over and completion) may trust it then.
    pub airspeed_valid: bool,
    /// Resting on the ground (touch-down and take-off logic).
    pub on_ground: bool,
    /// Height above the ground (m) for what acts near it (the landing's
    /// collective limit and land detector, the wind laws' touch-down lean
    /// cap): on sensors the rangefinder's while it has a valid reading,
    /// else the altitude −p_ned.z; on the truth the true height.
    pub height_m: f64,
    /// `height_m` is a rangefinder's measurement (false: the navigation
    /// altitude or the truth).
    pub height_ranged: bool,
    /// The accelerometer's mean specific force over the period just
    /// ended, body axes (m/s²), on sensors; `None` on the true state (the
    /// wind laws' force observer then differentiates the velocity).
    pub f_body: Option<Vector3<f64>>,
}

impl Estimate {
    /// The perfect estimate: the true state `s` with its air data `air`.
    pub fn from_truth(s: &State, air: &AeroState, on_ground: bool) -> Self {
        let q = s.attitude();
        Self {
            q,
            euler: euler_from_quat(&q),
            vertical: vertical_from_quat(&q),
            p_ned: s.p_ned,
            v_ned: q * s.v_body,
            v_body: s.v_body,
            w_body: s.w_body,
            airspeed_m_s: air.airspeed,
            alpha_rad: air.alpha,
            sideslip_rad: air.beta,
            airspeed_valid: true,
            on_ground,
            height_m: -s.p_ned.z,
            height_ranged: false,
            f_body: None,
        }
    }

    /// The perfect estimate of a plant as it is now (tests and tools; the
    /// simulation builds its estimate in `Simulation::estimate`).
    pub fn of_plant(plant: &Plant) -> Self {
        Self::from_truth(&plant.state, &plant.loads().aero, plant.on_ground)
    }

    /// Height above the ground plane (m, = −z).
    pub fn altitude_m(&self) -> f64 {
        -self.p_ned.z
    }
}
