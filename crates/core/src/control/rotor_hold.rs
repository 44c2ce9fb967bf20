//! Attitude and altitude held by the rotors alone, for the manoeuvres
//! between hover and wing-borne flight (transition and back-transition).
//!
//! Both fly the aircraft through attitudes where neither the VTOL cascade
//! (built around nose-down hover) nor the fixed-wing loops (built around a
//! lifting wing) apply, so both use the same two loops: a quaternion
//! attitude PD on the allocated double integrator, and an altitude PD that
//! asks the (pulling) collective for an upward acceleration.

use crate::control::pid::Pid;
use crate::control::{Allocator, AttitudeLoops, AttitudePids, PidGains, Virtual};
use crate::frames::{attitude_error_body, Euler};
use crate::params::Airframe;
use crate::rotors::rotor_axis_body;
use nalgebra::UnitQuaternion;

/// Loop memories of the rotor-borne attitude and altitude hold.
#[derive(Debug, Clone)]
pub struct RotorHold {
    alloc: Allocator,
    att: AttitudePids,
    alt: Pid,
    k_thrust_n: f64,
    mass_kg: f64,
    gravity_m_s2: f64,
}

impl RotorHold {
    /// Attitude loops with natural frequency `att_omega` (rad/s) and damping
    /// `att_zeta`; the altitude loop likewise; `ts` the control period.
    pub fn new(
        af: &Airframe,
        (att_omega, att_zeta): (f64, f64),
        (alt_omega, alt_zeta): (f64, f64),
        ts: f64,
    ) -> Self {
        let att = attitude_gains(att_omega, att_zeta);
        let (w, z) = (alt_omega, alt_zeta);
        // Altitude PD → upward acceleration demand (m/s²), derivative on the
        // measurement so that the hold does not kick.
        let g = af.gravity_m_s2;
        let alt = PidGains::new(w * w, 0.0, 2.0 * z / w, -g, g).d_on_measurement();
        Self {
            alloc: Allocator::new(af),
            att: AttitudePids::new([att; 3], ts),
            alt: Pid::new(alt, ts),
            k_thrust_n: af.k_thrust_n,
            mass_kg: af.mass_kg,
            gravity_m_s2: af.gravity_m_s2,
        }
    }

    /// The attitude loops placed anew at natural frequency `att_omega`
    /// (rad/s) and damping `att_zeta`, memories cleared; the altitude loop
    /// and the allocation are kept.
    pub fn set_attitude(&mut self, (att_omega, att_zeta): (f64, f64), ts: f64) {
        self.att = AttitudePids::new([attitude_gains(att_omega, att_zeta); 3], ts);
    }

    /// Forgets the loop memories (a new manoeuvre or phase starts).
    pub fn reset(&mut self) {
        self.att.reset();
        self.alt.reset();
    }

    /// Attitude PD from `q` toward `q_ref`, allocated at collective `u4`
    /// from the inputs applied last (`u_prev`). `euler_ref` is `q_ref` as
    /// the caller names it, for the log (near nose-down the 3-2-1 angles of
    /// a quaternion trade roll against yaw, so they are not recomputed).
    pub fn attitude(
        &mut self,
        q: &UnitQuaternion<f64>,
        q_ref: &UnitQuaternion<f64>,
        euler_ref: Euler,
        u4: f64,
        u_prev: &Virtual,
    ) -> (Virtual, AttitudeLoops) {
        let err = attitude_error_body(q, q_ref);
        let accel = self.att.update(&err, [false; 3]);
        let loops = AttitudeLoops {
            roll_ref: euler_ref.roll,
            pitch_ref: euler_ref.pitch,
            yaw_ref: euler_ref.yaw,
            attitude_error: err,
            accel_demand: accel,
        };
        (self.alloc.allocate(&accel, u4, u_prev, 0.03), loops)
    }

    /// The pulling collective |u4| (unclamped) whose upward thrust, with
    /// `other_up_n` (N) from elsewhere (the wing), gives m(g + a_up): a_up
    /// from the altitude PD holding `altitude_m` at the measured height
    /// `h_m`. `None` while the pulling thrust cannot lift (nose at or above
    /// the horizon); the altitude PD runs either way.
    pub fn pull_for_altitude(
        &mut self,
        altitude_m: f64,
        h_m: f64,
        q: &UnitQuaternion<f64>,
        u_prev: &Virtual,
        other_up_n: f64,
    ) -> Option<f64> {
        let a_up = self.alt.update(altitude_m, h_m);
        let up_per_pull = self.up_force_per_pull(q, u_prev);
        let need = self.mass_kg * (self.gravity_m_s2 + a_up) - other_up_n;
        (up_per_pull > 1e-3).then(|| need / up_per_pull)
    }

    /// Upward force (N, NED up) per unit of *pulling* collective (δ < 0 on
    /// both rotors) at attitude `q`, the rotors at the collective tilt of
    /// `u_prev`. Pulling thrust points along −X_B tilted by λ, so this is
    /// positive while the nose is below the horizon.
    fn up_force_per_pull(&self, q: &UnitQuaternion<f64>, u_prev: &Virtual) -> f64 {
        let axis_ned = q * rotor_axis_body(-u_prev.u2 / 2.0);
        2.0 * self.k_thrust_n * axis_ned.z
    }
}

/// PD on the allocated double integrator: s² + 2ζω s + ω². The limit is
/// above the rotors' authority (≈ 80 rad/s² in pitch in hover): the
/// allocation's actuator limits bind first.
fn attitude_gains(w: f64, z: f64) -> PidGains {
    let lim = 400.0;
    PidGains::new(w * w, 0.0, 2.0 * z / w, -lim, lim)
}

/// The attitude loops' ω (rad/s) behind actuator lags: `omega`, or less
/// where `omega_lag` (rad) over the lags `lag_s` (s) is slower; `None`
/// while `omega` stands (no lag, or the cap above it).
pub(crate) fn lag_limited_omega(omega: f64, omega_lag: f64, lag_s: f64) -> Option<f64> {
    (lag_s > 0.0 && omega_lag / lag_s < omega).then(|| omega_lag / lag_s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::mix;
    use crate::frames::quat_from_euler;
    use crate::rotors::RotorLoads;

    fn hold() -> RotorHold {
        RotorHold::new(&Airframe::default(), (10.0, 0.8), (2.0, 0.9), 0.02)
    }

    /// The force the rotors really make, from the mixer and the rotor model,
    /// must match the closed form at any nose-down-ish attitude.
    #[test]
    fn up_force_per_pull_matches_the_rotor_model() {
        let af = Airframe::default();
        let h = hold();
        for (pitch_deg, u2) in [(-90.0, 0.0), (-60.0, 0.2), (-30.0, -0.3), (10.0, 0.1)] {
            let q = quat_from_euler(Euler {
                roll: 0.0,
                pitch: f64::to_radians(pitch_deg),
                yaw: 0.4,
            });
            let u = Virtual {
                u1: 0.0,
                u2,
                u3: 0.0,
                u4: -0.5,
            };
            let loads = RotorLoads::new(&af, &mix(&u));
            let up_n = -(q * loads.force_body).z;
            let expected = 0.5 * h.up_force_per_pull(&q, &u);
            assert!(
                (up_n - expected).abs() < 1e-12,
                "pitch {pitch_deg}°: rotors {up_n} N, closed form {expected} N"
            );
        }
    }

    /// At the reference there is no error and no demand; away from it the
    /// demand opposes the error on each axis.
    #[test]
    fn attitude_demand_opposes_the_error() {
        let mut h = hold();
        let q_ref = quat_from_euler(Euler {
            roll: 0.0,
            pitch: -1.2,
            yaw: 0.3,
        });
        let (_, at_ref) = h.attitude(&q_ref, &q_ref, Euler::default(), -0.5, &Virtual::default());
        assert!(at_ref.accel_demand.norm() < 1e-12);
        h.reset();
        let q = q_ref * UnitQuaternion::from_euler_angles(0.05, -0.04, 0.03);
        let (_, off) = h.attitude(&q, &q_ref, Euler::default(), -0.5, &Virtual::default());
        for i in 0..3 {
            let (e, a) = (off.attitude_error[i], off.accel_demand[i]);
            assert!(e.abs() > 1e-3, "axis {i}: error {e}");
            assert!(
                a * e > 0.0,
                "axis {i}: demand {a} does not correct error {e}"
            );
        }
    }
}
