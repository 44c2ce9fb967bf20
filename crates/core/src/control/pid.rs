//! The discrete ISA PID of the authors' Simulink blocks (vskye-model.md §4):
//!
//! ```text
//! u_k = offset + Kc·e_k + I_k + (Kc·Td/Ts)·(e_k − e_{k−1})
//! I_k = I_{k−1} + (Kc·Ts/Ti)·e_k          (no integral when Ti = 0 or ∞)
//! ```
//!
//! No derivative filter, no derivative on the first sample (e_{−1} = e_0),
//! output clamped to its limits, and conditional integration: when the
//! output computed with the new increment would saturate, the increment is
//! dropped for that sample.

use crate::problem::{Problems, Validate};
use serde::{Deserialize, Serialize};

/// Gains and limits of one loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain Kc.
    pub kc: f64,
    /// Integral time Ti (s); 0 disables the integral.
    #[serde(default)]
    pub ti: f64,
    /// Derivative time Td (s).
    #[serde(default)]
    pub td: f64,
    /// Lower output limit.
    pub min: f64,
    /// Upper output limit.
    pub max: f64,
    /// Constant added to the output (e.g. the hover throttle).
    #[serde(default)]
    pub offset: f64,
    /// Differentiate −measurement instead of the error, so a reference step
    /// gives no derivative kick (not in the paper; off reproduces it).
    #[serde(default)]
    pub d_on_measurement: bool,
    /// Integral separation: integrate only while |e| is below this (0 =
    /// always). Lets a slow integral trim out a steady offset (wind)
    /// without winding up during large steps (not in the paper).
    #[serde(default)]
    pub integral_zone: f64,
    /// With a zone: also integrate outside it while the measurement's rate
    /// (known to `update_with_rate`) is below this (0 = never). The loop
    /// has then come to rest short of the reference, held off by a steady
    /// disturbance larger than the zone's P action (a strong wind), which
    /// only the integral can trim out (not in the paper).
    #[serde(default)]
    pub integrate_at_rest_below: f64,
}

impl PidGains {
    /// ISA gains K_c, T_i (s), T_d (s) and the output range, with no
    /// offset, derivative on the error and integration everywhere.
    pub const fn new(kc: f64, ti: f64, td: f64, min: f64, max: f64) -> Self {
        Self {
            kc,
            ti,
            td,
            min,
            max,
            offset: 0.0,
            d_on_measurement: false,
            integral_zone: 0.0,
            integrate_at_rest_below: 0.0,
        }
    }

    /// Integrates only while |error| is within `zone`.
    pub(crate) const fn with_integral_zone(mut self, zone: f64) -> Self {
        self.integral_zone = zone;
        self
    }

    /// Integrates outside the zone too while the measurement's rate is
    /// below `rate` (see `integrate_at_rest_below`).
    pub(crate) const fn with_integration_at_rest(mut self, rate: f64) -> Self {
        self.integrate_at_rest_below = rate;
        self
    }

    /// Adds `offset` to the output (a feed-forward trim).
    pub(crate) const fn with_offset(mut self, offset: f64) -> Self {
        self.offset = offset;
        self
    }

    /// Differentiates the measurement, not the error (no kick on a
    /// reference step).
    pub(crate) const fn d_on_measurement(mut self) -> Self {
        self.d_on_measurement = true;
        self
    }
}

impl Validate for PidGains {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self;
            finite_number[kc, td, min, max, offset, integral_zone, integrate_at_rest_below]);
        // An infinite integral time means no integral (a negative one is
        // refused below).
        crate::require!(
            out,
            path,
            self.ti,
            |v| !v.is_nan(),
            "must be a finite number, got {v}"
        );
        if self.ti < 0.0 || self.td < 0.0 {
            out.push(path, "ti and td must be ≥ 0");
        }
        if self.integral_zone < 0.0 || self.integrate_at_rest_below < 0.0 {
            out.push(
                path,
                "integral_zone and integrate_at_rest_below must be ≥ 0",
            );
        }
        if self.min > self.max {
            out.push(
                path,
                format!("min ({}) must not exceed max ({})", self.min, self.max),
            );
        }
    }
}

/// One PID loop with its memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    /// The loop's gains.
    pub gains: PidGains,
    /// Sample period Ts (s).
    pub ts: f64,
    integral: f64,
    prev: Option<f64>,
    /// Whether the last output was clamped.
    pub saturated: bool,
}

impl Pid {
    /// A loop at rest with these gains, sampled every `ts` seconds.
    pub fn new(gains: PidGains, ts: f64) -> Self {
        Self {
            gains,
            ts,
            integral: 0.0,
            prev: None,
            saturated: false,
        }
    }

    /// Forgets the integral and the previous sample.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.prev = None;
        self.saturated = false;
    }

    /// The integral term's current value (output units).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Sets the integral (e.g. to turn a lean held in a rotating frame).
    pub(crate) fn set_integral(&mut self, i: f64) {
        self.integral = i;
    }

    /// Preloads the integral so the output starts at `u` for zero error
    /// (bumpless hand-over between controllers).
    pub fn preload(&mut self, u: f64) {
        self.integral = if self.has_integral() {
            u - self.gains.offset
        } else {
            0.0
        };
        self.prev = None;
    }

    fn has_integral(&self) -> bool {
        self.gains.ti > 0.0 && self.gains.ti.is_finite()
    }

    /// One sample with reference `r` and measurement `y`.
    pub fn update(&mut self, r: f64, y: f64) -> f64 {
        self.update_inner(r, y, None, true)
    }

    /// One sample; with `hold` the integral keeps its value (the
    /// derivative memory is updated, unlike a preload): an outer limit or
    /// a short actuator clips what this loop asks for, so winding on would
    /// only store error to unwind later.
    pub(crate) fn update_holding(&mut self, r: f64, y: f64, hold: bool) -> f64 {
        self.update_inner(r, y, None, !hold)
    }

    /// One sample where the measurement's rate `y_rate` is known (e.g. a
    /// velocity): with `d_on_measurement` the derivative term is then
    /// `−Kc·Td·y_rate` instead of a finite difference.
    pub(crate) fn update_with_rate(&mut self, r: f64, y: f64, y_rate: f64) -> f64 {
        self.update_inner(r, y, Some(y_rate), true)
    }

    fn update_inner(&mut self, r: f64, y: f64, y_rate: Option<f64>, integrate: bool) -> f64 {
        let e = r - y;
        let g = self.gains;
        let d_signal = if g.d_on_measurement { -y } else { e };
        let prev = self.prev.unwrap_or(d_signal);
        self.prev = Some(d_signal);
        let p = g.kc * e;
        let d = match (g.d_on_measurement, y_rate) {
            (true, Some(rate)) => -g.kc * g.td * rate,
            _ => g.kc * g.td / self.ts * (d_signal - prev),
        };
        let at_rest = y_rate.is_some_and(|rate| rate.abs() < g.integrate_at_rest_below);
        let in_zone = g.integral_zone <= 0.0 || e.abs() < g.integral_zone || at_rest;
        let inc = if integrate && self.has_integral() && in_zone {
            g.kc * self.ts / g.ti * e
        } else {
            0.0
        };
        let raw = g.offset + p + self.integral + inc + d;
        if raw > g.max || raw < g.min {
            self.saturated = true;
            (g.offset + p + self.integral + d).clamp(g.min, g.max)
        } else {
            self.saturated = false;
            self.integral += inc;
            raw
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_a_hand_computed_sequence_with_saturation() {
        // Kc = 2, Ti = 0.5, Td = 0.1, Ts = 0.02, limits [-1, 1.5], offset 0.1.
        // Integral gain Kc·Ts/Ti = 0.08 per unit error, derivative Kc·Td/Ts = 10.
        let g = PidGains::new(2.0, 0.5, 0.1, -1.0, 1.5).with_offset(0.1);
        let mut pid = Pid::new(g, 0.02);
        let errors = [0.2, 0.25, 0.3, 0.3, 0.3, 0.3, -0.5, -0.5];
        // k0: e=0.2  P=0.4  I=0.016  D=0 (first sample) u=0.516
        // k1: e=0.25 P=0.5  I=0.036  D=0.5  u=1.136
        // k2: e=0.3  P=0.6  I=0.060  D=0.5  u=1.260
        // k3: e=0.3  P=0.6  I=0.084  D=0    u=0.784
        // k4: e=0.3  I=0.108 u=0.808; k5: I=0.132 u=0.832
        // k6: e=-0.5 P=-1.0 D=-8: raw=0.1-1-8+0.132-0.04 < -1 → clamp, I stays 0.132
        // k7: e=-0.5 P=-1.0 D=0  I=0.132-0.04=0.092 u=0.1-1+0.092=-0.808
        let expect = [0.516, 1.136, 1.26, 0.784, 0.808, 0.832, -1.0, -0.808];
        for (k, (&e, &u)) in errors.iter().zip(expect.iter()).enumerate() {
            let out = pid.update(e, 0.0);
            assert!((out - u).abs() < 1e-12, "sample {k}: {out} vs {u}");
        }
        assert!((pid.integral() - 0.092).abs() < 1e-12);
    }

    #[test]
    fn upper_saturation_freezes_the_integral() {
        let mut pid = Pid::new(PidGains::new(10.0, 1.0, 0.0, -1.0, 1.0), 0.02);
        for _ in 0..100 {
            assert_eq!(pid.update(1.0, 0.0), 1.0);
        }
        assert_eq!(pid.integral(), 0.0);
        assert!(pid.saturated);
    }

    #[test]
    fn holding_keeps_the_integral_but_not_the_derivative_memory() {
        let g = PidGains::new(1.0, 0.5, 0.1, -10.0, 10.0);
        let mut pid = Pid::new(g, 0.02);
        pid.update(1.0, 0.0);
        let i = pid.integral();
        // Held: P = 2, D = Kc·Td/Ts·(2 − 1) = 5, I unchanged.
        let out = pid.update_holding(2.0, 0.0, true);
        assert_eq!(pid.integral(), i);
        assert!((out - (2.0 + 5.0 + i)).abs() < 1e-12, "{out}");
        // Not held: the same as update.
        let mut twin = pid.clone();
        assert_eq!(pid.update_holding(2.0, 0.0, false), twin.update(2.0, 0.0));
        assert!(pid.integral() > i);
    }

    #[test]
    fn no_integral_when_ti_is_zero_or_infinite() {
        for ti in [0.0, f64::INFINITY] {
            let mut pid = Pid::new(PidGains::new(1.0, ti, 0.0, -10.0, 10.0), 0.02);
            for _ in 0..10 {
                assert_eq!(pid.update(1.0, 0.0), 1.0);
            }
        }
    }

    #[test]
    fn integral_zone_integrates_only_near_the_reference() {
        let g = PidGains::new(1.0, 1.0, 0.0, -100.0, 100.0).with_integral_zone(0.5);
        let mut pid = Pid::new(g, 0.02);
        pid.update(2.0, 0.0);
        assert_eq!(pid.integral(), 0.0);
        pid.update(0.4, 0.0);
        assert!((pid.integral() - 0.008).abs() < 1e-15);
    }

    #[test]
    fn outside_the_zone_it_integrates_only_at_rest() {
        let g = PidGains::new(1.0, 1.0, 0.0, -100.0, 100.0)
            .with_integral_zone(0.5)
            .with_integration_at_rest(0.05);
        let mut pid = Pid::new(g, 0.02);
        // Moving (0.2 > 0.05): outside the zone, no integral.
        pid.update_with_rate(2.0, 0.0, 0.2);
        assert_eq!(pid.integral(), 0.0);
        // At rest 2 short: Kc·Ts/Ti·e = 0.04.
        pid.update_with_rate(2.0, 0.0, -0.01);
        assert!((pid.integral() - 0.04).abs() < 1e-15);
        // Without a known rate the rule cannot apply.
        pid.update(2.0, 0.0);
        assert!((pid.integral() - 0.04).abs() < 1e-15);
        // Saturated at rest: conditional integration still drops it.
        let mut tight = Pid::new(PidGains { max: 2.0, ..g }, 0.02);
        tight.update_with_rate(2.0, 0.0, 0.0);
        assert_eq!(tight.integral(), 0.0);
    }

    #[test]
    fn derivative_on_measurement_has_no_setpoint_kick() {
        let g = PidGains::new(1.0, 0.0, 1.0, -100.0, 100.0).d_on_measurement();
        let mut pid = Pid::new(g, 0.02);
        pid.update(0.0, 0.0);
        assert_eq!(pid.update(5.0, 0.0), 5.0);
        // Measurement rising by 0.02 in one sample: D = -Kc·Td/Ts·0.02 = -1.
        assert!((pid.update(5.0, 0.02) - (4.98 - 1.0)).abs() < 1e-12);
    }
}
