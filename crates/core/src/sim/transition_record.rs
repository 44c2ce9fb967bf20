//! The figures of each transition and back-transition (`--report`),
//! recorded from the true state of every sample while one is flown.

use super::Simulation;
use crate::telemetry::Sample;
use nalgebra::Vector3;
use serde::Serialize;

/// The figures of one transition (`--report`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransitionReport {
    /// Index of the phase.
    pub phase: usize,
    /// Strategy (`paper`, `pitch_up`, `back_transition`).
    pub strategy: &'static str,
    /// The airframe's rotor reversal time (s).
    pub reversal_time_s: f64,
    /// When it started (s).
    pub start_s: f64,
    /// When the completion criterion was met (s), `None` if never.
    pub completed_s: Option<f64>,
    /// From start to completion (s).
    pub duration_s: Option<f64>,
    /// Start altitude minus the lowest altitude during the transition (m).
    pub altitude_loss_m: f64,
    /// Largest horizontal distance from the line through the start point
    /// along the transition bearing (m).
    pub lateral_deviation_m: f64,
    /// Largest angle of attack (deg).
    pub peak_alpha_deg: f64,
    /// Largest load factor.
    pub peak_load_factor: f64,
    /// Airspeed at the end (m/s).
    pub end_airspeed_m_s: f64,
}

pub(super) struct TransitionRecorder {
    pub(super) report: TransitionReport,
    pub(super) start_p: Vector3<f64>,
    bearing: f64,
}

impl TransitionRecorder {
    pub(super) fn new(
        phase: usize,
        strategy: &'static str,
        reversal_time_s: f64,
        start_s: f64,
        start_p: Vector3<f64>,
        bearing: f64,
    ) -> Self {
        let report = TransitionReport {
            phase,
            strategy,
            reversal_time_s,
            start_s,
            completed_s: None,
            duration_s: None,
            altitude_loss_m: 0.0,
            lateral_deviation_m: 0.0,
            peak_alpha_deg: 0.0,
            peak_load_factor: 0.0,
            end_airspeed_m_s: 0.0,
        };
        Self {
            report,
            start_p,
            bearing,
        }
    }
}

impl Simulation {
    /// Transition figures from each sample while a transition is flown.
    pub(super) fn record_transition(&mut self, s: &Sample) {
        let Some(rec) = &mut self.transition else {
            return;
        };
        if rec.report.completed_s.is_some() {
            return;
        }
        let r = &mut rec.report;
        r.altitude_loss_m = r.altitude_loss_m.max(s.state.p_ned.z - rec.start_p.z);
        let d = s.state.p_ned - rec.start_p;
        let lateral = (-rec.bearing.sin() * d.x + rec.bearing.cos() * d.y).abs();
        r.lateral_deviation_m = r.lateral_deviation_m.max(lateral);
        // α means little at walking speed (hovering it is just the fall direction).
        if s.airspeed >= 3.0 {
            r.peak_alpha_deg = r.peak_alpha_deg.max(s.alpha.abs().to_degrees());
        }
        r.peak_load_factor = r.peak_load_factor.max(s.load_factor);
        r.end_airspeed_m_s = s.airspeed;
    }

    pub(super) fn all_transitions(&self) -> Vec<TransitionReport> {
        let mut v = self.transitions.clone();
        if let Some(rec) = &self.transition {
            v.push(rec.report.clone());
        }
        v
    }
}
