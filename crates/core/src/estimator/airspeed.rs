//! Airspeed from the nose pitot, with a validity flag.
//!
//! The probe reads only the air-velocity component along X_B (see
//! `sensors::pitot`). It is trusted when it reads at least
//! `min_valid_m_s` and the flow angle — estimated as the angle between
//! the nose and the estimated ground velocity, i.e. assuming no wind — is
//! within `max_flow_angle_deg`. Otherwise (hover, climbing tail-first,
//! the start of the transition dive) the estimate falls back to the
//! estimated ground velocity along the nose, clipped at 0: what the probe
//! would read in still air, so there is no jump when it becomes valid,
//! and `valid` is false. Controllers that need airspeed (fixed wing,
//! transition completion) must check the flag.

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

/// (airspeed m/s, valid) from the latest pitot sample and the estimated
/// attitude and ground velocity.
pub fn airspeed(
    p: &AirspeedParams,
    pitot: Option<&PitotSample>,
    q: &UnitQuaternion<f64>,
    v_ned: &Vector3<f64>,
) -> (f64, bool) {
    let nose_ned = q * Vector3::x();
    let along = v_ned.dot(&nose_ned);
    let speed = v_ned.norm();
    // cos(flow angle) from the ground velocity; at low ground speed the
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
