//! Performance indices per flight phase (paper §5.2): ISE = ∫e² dt,
//! settling time, maximum error and overshoot for every controlled
//! variable, plus waypoint and transition figures.
//!
//! Settling time: for every reference step inside a phase (a jump of the
//! reference by more than ten floor bands in one sample), the time from the step until the error
//! enters and stays in the band `max(2 % of the step, floor)` until the next
//! step or the phase end; the phase's figure is the worst over its steps.
//! The floor is 0.05 m for positions, 0.1 m/s for speeds and 0.5° for
//! angles. A step that never settles gives `null`. Overshoot is the largest
//! excursion past the new reference, in percent of the step size.
//!
//! Inner-loop variables whose reference comes from an outer loop (θ_v, ψ_v,
//! roll, pitch) move continuously, so steps mean nothing there: they are
//! tracked as *regulation*, with settling time measured from the phase start
//! until the error stays within the floor band, and no overshoot. A variable
//! whose reference never steps in the phase is measured the same way.

use serde::Serialize;

/// How a variable is measured, for its settling band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quantity {
    /// A position or altitude (m).
    Position,
    /// A speed (m/s).
    Speed,
    /// An angle (rad).
    Angle,
}

impl Quantity {
    /// The settling band's floor: 0.05 m, 0.1 m/s or 0.5° (in rad).
    pub fn floor(self) -> f64 {
        match self {
            Quantity::Position => 0.05,
            Quantity::Speed => 0.1,
            Quantity::Angle => 0.5f64.to_radians(),
        }
    }
}

/// The RMS and the largest magnitude of an error over some steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RmsMax {
    /// Root mean square.
    pub rms: f64,
    /// Largest magnitude.
    pub max: f64,
}

/// The figures of one variable over one phase.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariableMetrics {
    /// The variable (`x`, `theta_v`, `airspeed`, …).
    pub name: String,
    /// Unit of `max_abs_error` (`m`, `m/s`, `rad`); ISE is in unit²·s.
    pub unit: &'static str,
    /// Integral of the squared error, ∫e² dt.
    pub ise: f64,
    /// Worst settling time over the phase's steps (s); `None`: never settled.
    pub settling_time_s: Option<f64>,
    /// Largest |reference − value| over the phase.
    pub max_abs_error: f64,
    /// Percent of the largest step; 0 when the phase has no step.
    pub overshoot: f64,
    /// Reference steps detected in the phase (0: measured as regulation).
    pub steps: usize,
}

#[derive(Debug, Clone)]
struct StepTrack {
    t0: f64,
    from: f64,
    to: f64,
    last_outside: Option<f64>,
    max_past: f64,
}

/// Accumulates one variable's error over a phase.
#[derive(Debug, Clone)]
pub(crate) struct Tracker {
    /// The variable, as in [`VariableMetrics::name`].
    pub name: String,
    /// What it measures, for its settling band.
    pub quantity: Quantity,
    dt: f64,
    ise: f64,
    max_abs: f64,
    last_ref: Option<f64>,
    current: Option<StepTrack>,
    settled: Vec<Option<f64>>,
    overshoots: Vec<f64>,
    t_end: f64,
    regulation: bool,
    t_first: Option<f64>,
    last_outside: Option<f64>,
    floor: Option<f64>,
}

impl Tracker {
    /// A tracker sampled every `dt` seconds (the control period).
    pub fn new(name: &str, quantity: Quantity, dt: f64) -> Self {
        Self {
            name: name.to_string(),
            quantity,
            dt,
            ise: 0.0,
            max_abs: 0.0,
            last_ref: None,
            current: None,
            settled: Vec::new(),
            overshoots: Vec::new(),
            t_end: 0.0,
            regulation: false,
            t_first: None,
            last_outside: None,
            floor: None,
        }
    }

    /// A step tracker with its own band floor (e.g. metres for fixed wing).
    pub(crate) fn with_floor(name: &str, quantity: Quantity, dt: f64, floor: f64) -> Self {
        Self {
            floor: Some(floor),
            ..Self::new(name, quantity, dt)
        }
    }

    /// A tracker for a variable with a continuously moving reference.
    pub(crate) fn regulation(name: &str, quantity: Quantity, dt: f64) -> Self {
        Self {
            regulation: true,
            ..Self::new(name, quantity, dt)
        }
    }

    fn floor(&self) -> f64 {
        self.floor.unwrap_or(self.quantity.floor())
    }

    fn band(&self, step: f64) -> f64 {
        (0.02 * step.abs()).max(self.floor())
    }

    /// Adds one sample (rectangle rule over the control period).
    pub fn add(&mut self, t: f64, reference: f64, actual: f64) {
        let e = reference - actual;
        self.ise += e * e * self.dt;
        self.max_abs = self.max_abs.max(e.abs());
        self.t_end = t;
        self.t_first.get_or_insert(t);
        if e.abs() > self.floor() {
            self.last_outside = Some(t);
        }
        if self.regulation {
            return;
        }
        if let Some(prev) = self.last_ref {
            // A jump of more than 10 floor bands in one sample is a step;
            // smaller changes (a ramping reference) move the current target.
            if (reference - prev).abs() > 10.0 * self.band(0.0) {
                self.close_step();
                self.current = Some(StepTrack {
                    t0: t,
                    from: prev,
                    to: reference,
                    last_outside: Some(t),
                    max_past: 0.0,
                });
            } else if let Some(s) = &mut self.current {
                // Small drifts of a moving reference follow the step.
                s.to = reference;
            }
        }
        self.last_ref = Some(reference);
        let band = self.current.as_ref().map(|s| self.band(s.to - s.from));
        if let (Some(s), Some(band)) = (&mut self.current, band) {
            if e.abs() > band {
                s.last_outside = Some(t);
            }
            let dir = (s.to - s.from).signum();
            s.max_past = s.max_past.max((actual - s.to) * dir);
        }
    }

    fn close_step(&mut self) {
        if let Some(s) = self.current.take() {
            let settled = match s.last_outside {
                Some(t) if t >= self.t_end - 1e-9 => None,
                Some(t) => Some(t + self.dt - s.t0),
                None => Some(0.0),
            };
            self.settled.push(settled);
            let size = (s.to - s.from).abs();
            self.overshoots.push(if size > 0.0 {
                100.0 * s.max_past.max(0.0) / size
            } else {
                0.0
            });
        }
    }

    /// Closes the last step and computes the phase's figures; `unit` is
    /// the error's unit for the report.
    pub fn finish(mut self, unit: &'static str) -> VariableMetrics {
        self.close_step();
        let settling_time_s = if self.regulation || self.settled.is_empty() {
            match self.last_outside {
                None => Some(0.0),
                Some(t) if t >= self.t_end - 1e-9 => None,
                Some(t) => Some(t + self.dt - self.t_first.unwrap_or(0.0)),
            }
        } else if self.settled.iter().all(|s| s.is_some()) {
            self.settled.iter().flatten().cloned().reduce(f64::max)
        } else {
            None
        };
        VariableMetrics {
            name: self.name,
            unit,
            ise: self.ise,
            settling_time_s,
            max_abs_error: self.max_abs,
            overshoot: self.overshoots.iter().cloned().fold(0.0, f64::max),
            steps: self.settled.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_step_settles_at_the_analytic_time() {
        // y = A(1 - exp(-t/τ)) after a step of A = 10 m at t = 1 s: the 2 %
        // band (0.2 m, above the 0.05 m floor) is entered at τ ln 50 = 3.912 τ.
        let dt = 0.001;
        let tau = 0.5;
        let mut tr = Tracker::new("x", Quantity::Position, dt);
        for k in 0..10_000 {
            let t = k as f64 * dt;
            let (r, y) = if t < 1.0 {
                (0.0, 0.0)
            } else {
                (10.0, 10.0 * (1.0 - (-(t - 1.0) / tau).exp()))
            };
            tr.add(t, r, y);
        }
        let m = tr.finish("m");
        let expect = tau * 50f64.ln();
        assert!(
            (m.settling_time_s.unwrap() - expect).abs() < 2.0 * dt,
            "{:?}",
            m.settling_time_s
        );
        // ISE of e = A exp(-t/τ) is A² τ/2 (rectangle rule: error ~A² dt/2).
        assert!((m.ise - 100.0 * tau / 2.0).abs() < 0.1, "{}", m.ise);
        assert_eq!(m.overshoot, 0.0);
        assert_eq!(m.steps, 1);
    }

    #[test]
    fn overshoot_and_unsettled_steps() {
        let dt = 0.01;
        let mut tr = Tracker::new("x", Quantity::Position, dt);
        tr.add(0.0, 0.0, 0.0);
        tr.add(0.01, 2.0, 0.0);
        tr.add(0.02, 2.0, 2.5);
        tr.add(0.03, 2.0, 1.0);
        let m = tr.finish("m");
        assert!((m.overshoot - 25.0).abs() < 1e-9);
        assert_eq!(m.settling_time_s, None);
    }
}
