//! Discrete 1-cosine gusts (MIL-F-8785C 3.7.4 shape, in time): each adds
//! ½ v_peak (1 − cos(2π (t − t_s)/duration_s)) inside its window.
//!
//! The gust is a function of time, the same everywhere (not frozen in
//! space): a mission says *when* the aircraft meets it, which is what a
//! flight test of a loop's gust response wants.

use super::spec::GustSpec;
use nalgebra::Vector3;
use std::f64::consts::TAU;

/// The 1-cosine factor in [0, 1] at `t_s` of a gust starting at `start_s`
/// and lasting `duration_s` (> 0): zero outside the closed window.
pub fn one_minus_cosine(t_s: f64, start_s: f64, duration_s: f64) -> f64 {
    let x = (t_s - start_s) / duration_s;
    if (0.0..=1.0).contains(&x) {
        0.5 * (1.0 - (TAU * x).cos())
    } else {
        0.0
    }
}

/// Sum of all gusts at `t_s` (m/s, NED).
pub fn gusts_ned(gusts: &[GustSpec], t_s: f64) -> Vector3<f64> {
    gusts.iter().fold(Vector3::zeros(), |acc, g| {
        acc + Vector3::from(g.velocity_ned) * one_minus_cosine(t_s, g.t_s, g.duration_s)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gust(t_s: f64, duration_s: f64, v: [f64; 3]) -> GustSpec {
        GustSpec {
            t_s,
            duration_s,
            velocity_ned: v,
        }
    }

    #[test]
    fn shape_is_exactly_one_minus_cosine() {
        let g = [gust(2.0, 4.0, [0.0, 6.0, -2.0])];
        // Zero before, at both ends and after; peak in the middle; half at
        // the quarter points; the closed form at an arbitrary instant.
        assert_eq!(gusts_ned(&g, 1.999), Vector3::zeros());
        assert_eq!(gusts_ned(&g, 2.0), Vector3::zeros());
        assert_eq!(gusts_ned(&g, 6.0001), Vector3::zeros());
        assert!((gusts_ned(&g, 6.0) - Vector3::zeros()).norm() < 1e-15);
        assert!((gusts_ned(&g, 4.0) - Vector3::new(0.0, 6.0, -2.0)).norm() < 1e-15);
        assert!((gusts_ned(&g, 3.0) - Vector3::new(0.0, 3.0, -1.0)).norm() < 1e-15);
        assert!((gusts_ned(&g, 5.0) - Vector3::new(0.0, 3.0, -1.0)).norm() < 1e-15);
        let t: f64 = 2.7;
        let f = 0.5 * (1.0 - (std::f64::consts::PI * (t - 2.0) / 2.0).cos());
        assert_eq!(gusts_ned(&g, t), Vector3::new(0.0, 6.0, -2.0) * f);
        // Symmetric about the peak and never above it.
        for k in 0..=400 {
            let dt = k as f64 * 0.005;
            let (a, b) = (gusts_ned(&g, 4.0 - dt), gusts_ned(&g, 4.0 + dt));
            assert!((a - b).norm() < 1e-12);
            assert!(a.y <= 6.0 && a.y >= 0.0);
        }
    }

    #[test]
    fn overlapping_gusts_add() {
        let a = gust(0.0, 3.0, [1.0, 0.0, 0.0]);
        let b = gust(1.0, 1.5, [0.0, 2.0, 0.5]);
        let both = [a.clone(), b.clone()];
        for k in 0..=80 {
            let t = -0.5 + k as f64 * 0.05;
            let sum =
                gusts_ned(std::slice::from_ref(&a), t) + gusts_ned(std::slice::from_ref(&b), t);
            assert_eq!(gusts_ned(&both, t), sum);
        }
        // Where both act the sum exceeds each.
        // t = 1.5: the middle of a (factor 1), a third into b (factor ¾).
        let t = 1.5;
        assert!((gusts_ned(&both, t) - Vector3::new(1.0, 1.5, 0.375)).norm() < 1e-12);
    }
}
