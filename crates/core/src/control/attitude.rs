//! The attitude loops every wing-borne and rotor-borne manoeuvre shares:
//! one PID per body axis on the quaternion attitude error (regular at any
//! attitude, unlike Euler angles near ±90° pitch), each asking for an
//! angular acceleration that the [`Allocator`](super::Allocator) turns
//! into rotor commands.

use crate::control::pid::{Pid, PidGains};
use crate::frames::attitude_error_body;
use nalgebra::{UnitQuaternion, Vector3};

/// What the attitude loops were asked and asked for at one control step
/// (fixed wing, transition and back-transition alike).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeLoops {
    /// Roll reference φ (rad), 3-2-1.
    pub roll_ref: f64,
    /// Pitch reference θ (rad).
    pub pitch_ref: f64,
    /// Yaw reference ψ (rad).
    pub yaw_ref: f64,
    /// Body-axis attitude error (rad).
    pub attitude_error: Vector3<f64>,
    /// Angular-acceleration demand of the loops (rad/s², body axes).
    pub accel_demand: Vector3<f64>,
}

/// Three PIDs (body x, y, z) from the attitude error to an
/// angular-acceleration demand (rad/s²).
#[derive(Debug, Clone, PartialEq)]
pub struct AttitudePids {
    /// The loops of body x, y and z.
    pub axes: [Pid; 3],
}

impl AttitudePids {
    /// Three loops with these gains, sampled every `ts` seconds.
    pub fn new([x, y, z]: [PidGains; 3], ts: f64) -> Self {
        Self {
            axes: [Pid::new(x, ts), Pid::new(y, ts), Pid::new(z, ts)],
        }
    }

    /// Forgets every loop's memory.
    pub fn reset(&mut self) {
        self.axes.iter_mut().for_each(Pid::reset);
    }

    /// The demand that corrects the body-axis error `err` (from
    /// [`error`]); an axis whose `hold` is set keeps its integral (it is
    /// short of authority in the direction the integral would wind).
    pub fn update(&mut self, err: &Vector3<f64>, hold: [bool; 3]) -> Vector3<f64> {
        let [x, y, z] = &mut self.axes;
        Vector3::new(
            x.update_holding(err.x, 0.0, hold[0]),
            y.update_holding(err.y, 0.0, hold[1]),
            z.update_holding(err.z, 0.0, hold[2]),
        )
    }
}

/// Body-axis attitude error (rad) from `q` to `q_ref`.
pub fn error(q: &UnitQuaternion<f64>, q_ref: &UnitQuaternion<f64>) -> Vector3<f64> {
    attitude_error_body(q, q_ref)
}
