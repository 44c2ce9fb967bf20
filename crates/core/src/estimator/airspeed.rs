//! Airspeed from the nose pitot, with a validity flag.
//!
//! The probe reads only the air-velocity component along X_B (see
//! `sensors::pitot`). It is trusted when it reads at least
//! `min_valid_m_s` and the flow angle — the angle between the nose and
//! the estimated air-relative velocity: the ground velocity less the wind
//! estimate (`estimator::wind`) when the autopilot has one, else the
//! ground velocity, i.e. assuming no wind — is within
//! `max_flow_angle_deg`. Otherwise (hover, climbing tail-first, the start
//! of the transition dive) the estimate falls back to that air-relative
//! velocity along the nose, clipped at 0: what the probe would read, so
//! there is no jump when it becomes valid, and `valid` is false.
//! Controllers that need airspeed (fixed wing, transition completion)
//! must check the flag.
//!
//! Issue 20: judged on the ground velocity, a 9-11 m/s crosswind on the
//! fixed-wing legs put the flow angle past 20° with the pitot reading
//! 18.5 m/s of good air: the pitot was rejected, the airspeed fell back to
//! the ground speed along the nose, α read 20° and the stall guard dived
//! the aircraft into the ground.

use crate::problem::{Problems, Validate};
use crate::sensors::PitotSample;
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// `[estimator.airspeed]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AirspeedParams {
    /// Below this the pitot reading is not trusted (m/s): 5, where 1 Pa
    /// of noise is already 0.16 m/s (atmosphere-sensors-notes §2.4).
    pub min_valid_m_s: f64,
    /// Above this flow angle a plain pitot is badly wrong (°): 20 (NACA
    /// TN-2530 via BasicAirData).
    pub max_flow_angle_deg: f64,
    /// Air density for Δp → airspeed (kg/m³).
    pub rho_kg_m3: f64,
}

impl Default for AirspeedParams {
    fn default() -> Self {
        Self {
            min_valid_m_s: 5.0,
            max_flow_angle_deg: 20.0,
            rho_kg_m3: 1.225,
        }
    }
}

impl Validate for AirspeedParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; non_negative[min_valid_m_s], positive[max_flow_angle_deg, rho_kg_m3]);
    }
}

/// (airspeed m/s, valid) from the latest pitot sample, the estimated
/// attitude and ground velocity, and the wind estimate (m/s, NED) if any.
pub fn airspeed(
    p: &AirspeedParams,
    pitot: Option<&PitotSample>,
    q: &UnitQuaternion<f64>,
    v_ned: &Vector3<f64>,
    wind_ned: Option<&Vector3<f64>>,
) -> (f64, bool) {
    let v_air = match wind_ned {
        Some(w) => v_ned - w,
        None => *v_ned,
    };
    let nose_ned = q * Vector3::x();
    let along = v_air.dot(&nose_ned);
    let speed = v_air.norm();
    // cos(flow angle) from the air-relative velocity; at low speed the
    // direction is noise, so only the pitot threshold decides.
    let flow_ok =
        speed < p.min_valid_m_s || along >= speed * p.max_flow_angle_deg.to_radians().cos();
    if let Some(s) = pitot {
        let v = s.airspeed_m_s(p.rho_kg_m3);
        if v >= p.min_valid_m_s && flow_ok {
            return (v, true);
        }
    }
    (along.max(0.0), false)
}
