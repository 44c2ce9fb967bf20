//! Reference shaping shared by the controllers: a slew-rate limit, a
//! proportional approach with a rate cap, a rate- and acceleration-limited
//! reference model, and the dwell timer of every "held for" criterion.

/// Moves `prev` toward `target` by at most `max_step` (starts at target).
pub fn slew(prev: Option<f64>, target: f64, max_step: f64) -> f64 {
    match prev {
        Some(p) => p + (target - p).clamp(-max_step, max_step),
        None => target,
    }
}

/// One step from `prev` toward `target` at `per_s` × the remaining
/// distance, at most `max_step`: fast far away, slowing on the last part
/// (the transitions' pitch ramps).
pub fn approach(prev: f64, target: f64, per_s: f64, max_step: f64, ts: f64) -> f64 {
    prev + ((target - prev) * per_s * ts).clamp(-max_step, max_step)
}

/// The pitch reference of a transition ramp, held between steps: each step
/// [`approach`]es the target at `approach_per_s` × the remaining angle, at
/// most `rate_deg_s`, from where the ramp was (or from `from` on its first
/// step).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PitchRamp {
    reference: Option<f64>,
}

impl PitchRamp {
    /// Forgets the reference: the next step starts from its `from`.
    pub fn reset(&mut self) {
        self.reference = None;
    }

    /// Holds the reference at `pitch` (rad), to ramp on from there.
    pub fn start_at(&mut self, pitch: f64) {
        self.reference = Some(pitch);
    }

    /// One control step toward `target` (rad); returns the new reference.
    pub fn step(
        &mut self,
        from: f64,
        target: f64,
        rate_deg_s: f64,
        approach_per_s: f64,
        ts: f64,
    ) -> f64 {
        let max_step = rate_deg_s.to_radians() * ts;
        let prev = self.reference.unwrap_or(from);
        let pitch = approach(prev, target, approach_per_s, max_step, ts);
        self.reference = Some(pitch);
        pitch
    }
}

/// One step of a reference model: `(value, rate)` toward `target`,
/// critically damped at `omega`, with |rate| ≤ `max_rate` and |accel| ≤
/// `max_accel` (starts at the target, at rest).
pub fn shape(
    prev: Option<(f64, f64)>,
    target: f64,
    omega: f64,
    max_rate: f64,
    max_accel: f64,
    ts: f64,
) -> (f64, f64) {
    let Some((x, v)) = prev else {
        return (target, 0.0);
    };
    let a = (omega * omega * (target - x) - 2.0 * omega * v).clamp(-max_accel, max_accel);
    let v = (v + a * ts).clamp(-max_rate, max_rate);
    (x + v * ts, v)
}

/// `x` clamped into [0, 1]; 1 (no protection) when it is not a number.
pub fn fraction(x: f64) -> f64 {
    if x.is_nan() {
        1.0
    } else {
        x.clamp(0.0, 1.0)
    }
}

/// "Has held for `hold_s`": when a condition became true and stayed true.
/// A completion criterion (transition level, back-transition settled,
/// waypoint dwell) is met once it has held continuously for its time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Dwell {
    since: Option<f64>,
}

impl Dwell {
    /// Feeds the condition at time `t` (s); true once it has held for
    /// `hold_s` (to 1e-9 s, so a hold of n steps is met on the n-th step).
    pub fn held(&mut self, condition: bool, t: f64, hold_s: f64) -> bool {
        if condition {
            let since = *self.since.get_or_insert(t);
            t - since >= hold_s - 1e-9
        } else {
            self.since = None;
            false
        }
    }

    /// When the condition started to hold, while it holds.
    pub fn since(&self) -> Option<f64> {
        self.since
    }

    /// Forgets the condition's start.
    pub fn reset(&mut self) {
        self.since = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dwell_needs_the_condition_held_without_a_break() {
        let mut d = Dwell::default();
        let ts = 0.02;
        // 0.1 s hold at 50 Hz: met on the sixth true sample (t0 + 5 Ts).
        let cond = [true, true, false, true, true, true, true, true, true];
        let met: Vec<bool> = cond
            .iter()
            .enumerate()
            .map(|(k, &c)| d.held(c, k as f64 * ts, 0.1))
            .collect();
        assert_eq!(
            met,
            [false, false, false, false, false, false, false, false, true]
        );
        assert_eq!(d.since(), Some(3.0 * ts));
        d.held(false, 1.0, 0.1);
        assert_eq!(d.since(), None);
        // A zero hold is met at once.
        assert!(d.held(true, 2.0, 0.0));
    }

    #[test]
    fn approach_is_proportional_then_rate_capped() {
        // 10 away at 8 /s over 0.02 s: 1.6 wanted, capped at 0.5.
        assert_eq!(approach(0.0, 10.0, 8.0, 0.5, 0.02), 0.5);
        // 1 away: 0.16, under the cap.
        assert!((approach(0.0, 1.0, 8.0, 0.5, 0.02) - 0.16).abs() < 1e-15);
        assert_eq!(slew(Some(1.0), -3.0, 0.25), 0.75);
        assert_eq!(slew(None, -3.0, 0.25), -3.0);
    }

    #[test]
    fn reference_model_respects_its_rate_and_acceleration_limits() {
        let ts = 0.02;
        let mut x = Some((0.0, 0.0));
        let mut prev_v = 0.0;
        for _ in 0..500 {
            let (p, v) = shape(x, 1.0, 3.0, 0.5, 2.0, ts);
            assert!(v.abs() <= 0.5 + 1e-12);
            assert!(((v - prev_v) / ts).abs() <= 2.0 + 1e-9);
            prev_v = v;
            x = Some((p, v));
        }
        let (p, v) = x.unwrap();
        assert!((p - 1.0).abs() < 1e-6 && v.abs() < 1e-6, "{p} {v}");
    }
}
