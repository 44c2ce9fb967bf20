//! Flight-envelope figures of one phase (`--report`): how close the flight
//! came to the edges a flight-control engineer watches — angle of attack,
//! load factor and the airspeed margin over the stall.

use crate::telemetry::{Mode, Sample};
use serde::Serialize;

/// Below this airspeed (m/s) α means little (hovering it is just the
/// direction of the drift), so it is not counted; the transition report
/// uses the same rule.
pub const ALPHA_MIN_AIRSPEED_M_S: f64 = 3.0;

/// The envelope figures of one phase.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Envelope {
    /// Largest |α| (deg) at ≥ 3 m/s of airspeed; 0 if never that fast.
    pub peak_alpha_deg: f64,
    /// Largest non-gravity force over the weight.
    pub peak_load_factor: f64,
    /// Smallest V − V_stall·√n (m/s) in wing-borne (fixed-wing) flight,
    /// the stall speed raised by the load factor; `None` when the phase
    /// flew no sample on the wing.
    pub min_stall_margin_m_s: Option<f64>,
}

impl Default for Envelope {
    fn default() -> Self {
        Self {
            peak_alpha_deg: 0.0,
            peak_load_factor: 0.0,
            min_stall_margin_m_s: None,
        }
    }
}

impl Envelope {
    /// Folds one sample in; `stall_speed_m_s` is the 1 g stall speed.
    pub fn add(&mut self, s: &Sample, stall_speed_m_s: f64) {
        if s.airspeed >= ALPHA_MIN_AIRSPEED_M_S {
            self.peak_alpha_deg = self.peak_alpha_deg.max(s.alpha.abs().to_degrees());
        }
        self.peak_load_factor = self.peak_load_factor.max(s.load_factor);
        if s.mode == Mode::FixedWing {
            let margin = s.airspeed - stall_speed_m_s * s.load_factor.max(0.0).sqrt();
            self.min_stall_margin_m_s =
                Some(self.min_stall_margin_m_s.map_or(margin, |m| m.min(margin)));
        }
    }

    /// One line for the printed summary.
    pub fn describe(&self) -> String {
        let margin = self
            .min_stall_margin_m_s
            .map_or(String::new(), |m| format!(", stall margin ≥ {m:.2} m/s"));
        format!(
            "envelope: peak α {:.1}°, peak load factor {:.2}{margin}",
            self.peak_alpha_deg, self.peak_load_factor
        )
    }
}
