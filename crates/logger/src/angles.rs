//! Angles read as angles: heading, yaw, course and bearing are plotted
//! continuously. Each measured angle is unwrapped (a step to the next
//! sample is taken as the shorter way round, so a course through ±180°
//! reads 179°, 181° rather than 179°, −179°), and the angles compared with
//! it (its reference, its estimate, the course beside the yaw) are put on
//! the same branch, within ±180° of it. An unwrapped series restarts on
//! the principal branch (−180°…180°) each time its plot's gate reopens, so
//! a yaw that spun in the hover (where it is singular) does not start the
//! cruise at 720°.

/// The wrap of `deg` into [−180°, 180°).
pub fn wrap180(deg: f64) -> f64 {
    deg - 360.0 * ((deg + 180.0) / 360.0).floor()
}

/// `deg` moved by whole turns to within ±180° of `anchor`.
pub fn same_branch(anchor: f64, deg: f64) -> f64 {
    anchor + wrap180(deg - anchor)
}

/// One angle series being unwrapped.
#[derive(Debug, Default, Clone, Copy)]
pub struct Unwrap {
    last: Option<f64>,
}

impl Unwrap {
    /// The next value (degrees, any branch) on the series' branch; a
    /// non-finite value passes through and leaves the series where it was.
    pub fn next(&mut self, deg: f64) -> f64 {
        let u = match self.last {
            Some(last) => same_branch(last, deg),
            None => wrap180(deg),
        };
        if u.is_finite() {
            self.last = Some(u);
        }
        u
    }

    /// The next value starts on the principal branch.
    pub fn reset(&mut self) {
        self.last = None;
    }
}

/// The unwrapped series of one destination's plots.
#[derive(Debug, Default)]
pub(super) struct Angles {
    /// The hover heading φ_v (VTOL heading plot, estimate plot).
    pub(super) heading: Unwrap,
    /// The 3-2-1 yaw of the fixed-wing yaw plot.
    pub(super) yaw: Unwrap,
    /// The 3-2-1 yaw of the estimate plot (never gated).
    pub(super) est_yaw: Unwrap,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_keeps_the_angle() {
        for (x, w) in [
            (0.0, 0.0),
            (190.0, -170.0),
            (-190.0, 170.0),
            (540.0, -180.0),
        ] {
            assert!((wrap180(x) - w).abs() < 1e-12, "{x}");
        }
        assert!((same_branch(350.0, -5.0) - 355.0).abs() < 1e-12);
        assert!((same_branch(-350.0, 5.0) + 355.0).abs() < 1e-12);
    }

    #[test]
    fn a_heading_through_180_has_no_jump() {
        // A turn of 540° at 3°/step, wrapped as the sensors report it.
        let mut u = Unwrap::default();
        let raw: Vec<f64> = (0..=180).map(|k| wrap180(150.0 + 3.0 * k as f64)).collect();
        assert!(
            raw.windows(2).any(|w| (w[1] - w[0]).abs() > 300.0),
            "the raw series jumps"
        );
        let out: Vec<f64> = raw.iter().map(|&x| u.next(x)).collect();
        for (k, w) in out.windows(2).enumerate() {
            assert!((w[1] - w[0] - 3.0).abs() < 1e-9, "step {k}: {w:?}");
        }
        assert!((out[180] - 690.0).abs() < 1e-9);
        // Its reference, given wrapped, follows it on its branch.
        assert!((same_branch(out[20], wrap180(212.0)) - 212.0).abs() < 1e-9);
        assert!(u.next(f64::NAN).is_nan());
        assert!(
            (u.next(wrap180(693.0)) - 693.0).abs() < 1e-9,
            "NaN leaves it"
        );
        u.reset();
        assert!(
            (u.next(693.0) + 27.0).abs() < 1e-9,
            "restart on the principal branch"
        );
    }
}
