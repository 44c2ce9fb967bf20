//! The transition corridor: where in (airspeed, pitch) the V-Skye can hold
//! its altitude on a level path within its actuator limits.
//!
//! Tilt-rotor engineers draw a conversion as a path through this band. The
//! V-Skye has two longitudinal controls, the collective throttle δ and the
//! collective tilt λ, which together set the thrust vector in the body's
//! x-z plane. At an airspeed V and pitch θ on a level path north they
//! balance two of the three longitudinal equations: the vertical force (the
//! altitude is held) and the pitch moment (the attitude is held). What is
//! left is the along-track force: there the aircraft speeds up or brakes.
//! Both balances are affine in the thrust vector (the model has no prop
//! wash and the reaction torques of a collective cancel), so each (V, θ)
//! has exactly one thrust vector, reached pushing (δ > 0, near +X_B) or
//! pulling (δ < 0, near −X_B, the hover sense) or not at all.
//!
//! The corridor is every (V, θ) where that thrust is within |δ| ≤ 1 and
//! |λ| ≤ the tilt limit and the along-track acceleration within a bound
//! (a transition accelerates, but not at any rate); steady level flight is
//! its zero-acceleration line (at V = 0 the nose-down hover, above the
//! stall speed [`super::level_trim`]'s point). On a level path α = θ, so
//! the stall lines are θ = ±α_stall.
//!
//! Everything comes from the full non-linear model
//! ([`crate::dynamics::derivative`]), like the trims.

use crate::dynamics::derivative;
use crate::params::Airframe;
use nalgebra::{Matrix2, Vector2, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

/// One (airspeed, pitch) point where the altitude and attitude can be held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorridorCell {
    /// Airspeed of the level path (m/s).
    pub airspeed_m_s: f64,
    /// 3-2-1 pitch θ (rad), = α on the level path.
    pub pitch_rad: f64,
    /// Which way the rotors blow there.
    pub branch: Branch,
    /// Collective throttle δ (< 0 pulling, > 0 pushing).
    pub delta: f64,
    /// Collective tilt λ (rad).
    pub lambda_rad: f64,
    /// What the unbalanced along-track force does (m/s², + speeds up).
    pub accel_along_m_s2: f64,
}

/// Which way the rotors blow. The pitch-up
/// transition flies on the pulling branch (thrust toward the tail, as in
/// the hover) and reverses onto the pushing one (fixed wing).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Branch {
    /// Thrust toward the tail (δ < 0), as in the hover.
    Pulling,
    /// Thrust toward the nose (δ > 0), as in fixed-wing flight.
    Pushing,
}

impl Branch {
    fn sign(self) -> f64 {
        match self {
            Branch::Pulling => -1.0,
            Branch::Pushing => 1.0,
        }
    }
}

/// The corridor at one airspeed.
#[derive(Debug, Clone, PartialEq)]
pub struct CorridorColumn {
    /// Airspeed of the level path (m/s).
    pub airspeed_m_s: f64,
    /// The grid pitches inside the corridor, ascending.
    pub cells: Vec<CorridorCell>,
    /// Steady level flight (zero along-track acceleration), refined off the
    /// grid, ascending in pitch.
    pub trims: Vec<CorridorCell>,
}

impl CorridorColumn {
    /// Lowest and highest pitch (rad) inside the corridor.
    pub fn pitch_range_rad(&self) -> Option<(f64, f64)> {
        Some((self.cells.first()?.pitch_rad, self.cells.last()?.pitch_rad))
    }
}

/// (vertical acceleration, pitch acceleration) and the along-track
/// acceleration, NED, at rest in rotation (ω = 0, so the NED acceleration
/// is the rotated body one).
fn accelerations(
    af: &Airframe,
    v: f64,
    theta: f64,
    delta: f64,
    lambda: f64,
) -> (Vector2<f64>, f64) {
    // The trim solver's level path north: the same state and actuators.
    let (s, act) = super::trim_condition(v, &Vector3::new(theta, lambda, delta));
    let d = derivative(af, &s, &act, &Vector3::zeros());
    let a_ned = s.attitude() * d.v_body;
    (Vector2::new(a_ned.z, d.w_body.y), a_ned.x)
}

/// Throttle and tilt that give the body thrust (x, z) on `branch`.
fn actuators_for(af: &Airframe, f_xz: &Vector2<f64>, branch: Branch) -> (f64, f64) {
    let s = branch.sign();
    let delta = s * f_xz.norm() / (2.0 * af.k_thrust_n);
    (delta, (-s * f_xz[1]).atan2(s * f_xz[0]))
}

/// The one body thrust (x, z) that balances the vertical force and the
/// pitch moment at (v, θ), whatever the actuators can reach, and the
/// along-track acceleration it leaves; `None` where the balance is singular.
fn balance(af: &Airframe, v: f64, theta: f64) -> Option<(Vector2<f64>, f64)> {
    // Affine in the thrust: two solves (the second polishes round-off).
    let f = |x: &Vector2<f64>| {
        let (d, l) = actuators_for(af, x, Branch::Pushing);
        accelerations(af, v, theta, d, l)
    };
    let mut x = Vector2::new(1.0, 0.0);
    let h = 0.5;
    for _ in 0..2 {
        let r = f(&x).0;
        let mut jac = Matrix2::zeros();
        for k in 0..2 {
            let (mut xp, mut xm) = (x, x);
            xp[k] += h;
            xm[k] -= h;
            jac.set_column(k, &((f(&xp).0 - f(&xm).0) / (2.0 * h)));
        }
        x += jac.lu().solve(&(-r))?;
    }
    let (r, accel) = f(&x);
    (r.amax() < 1e-9).then_some((x, accel))
}

/// The balance at (v, θ) as a corridor cell, if the rotors can give it.
fn cell(af: &Airframe, v: f64, theta: f64) -> Option<CorridorCell> {
    let (f_xz, accel) = balance(af, v, theta)?;
    [Branch::Pushing, Branch::Pulling]
        .into_iter()
        .find_map(|branch| {
            let (delta, lambda) = actuators_for(af, &f_xz, branch);
            let ok = delta.abs() <= 1.0 && lambda.abs() <= af.tilt_limit_rad;
            ok.then_some(CorridorCell {
                airspeed_m_s: v,
                pitch_rad: theta,
                branch,
                delta,
                lambda_rad: lambda,
                accel_along_m_s2: accel,
            })
        })
}

/// Pitch (rad) of zero along-track acceleration between `lo` and `hi`
/// (where it changes sign), by bisection on the unconstrained balance.
fn trim_pitch(af: &Airframe, v: f64, mut lo: (f64, f64), mut hi: (f64, f64)) -> Option<f64> {
    while hi.0 - lo.0 > 1e-13 {
        let mid = 0.5 * (lo.0 + hi.0);
        let (_, a) = balance(af, v, mid)?;
        if a.signum() == lo.1.signum() {
            lo = (mid, a);
        } else {
            hi = (mid, a);
        }
    }
    Some(if lo.1.abs() <= hi.1.abs() { lo.0 } else { hi.0 })
}

/// The corridor's edge beyond trim `t` in the direction of `step` (rad):
/// where the along-track acceleration reaches the bound or the rotors run
/// out, whichever comes first, within one grid step.
fn band_edge(af: &Airframe, t: &CorridorCell, step: f64, limit: f64) -> Option<CorridorCell> {
    let ok = |th: f64| cell(af, t.airspeed_m_s, th).filter(|c| c.accel_along_m_s2.abs() <= limit);
    let (mut lo, mut hi) = (
        t.pitch_rad,
        (t.pitch_rad + step).clamp(-FRAC_PI_2, FRAC_PI_2),
    );
    let mut last = ok(lo)?;
    if let Some(c) = ok(hi) {
        return Some(c);
    }
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        match ok(mid) {
            Some(c) => {
                last = c;
                lo = mid;
            }
            None => hi = mid,
        }
    }
    Some(last)
}

/// The corridor at each airspeed of `airspeeds_m_s`, on a pitch grid from
/// −90° to +90° in steps of about `pitch_step_rad`, keeping the cells whose
/// along-track acceleration is within ±`accel_limit_m_s2`.
pub fn corridor(
    af: &Airframe,
    airspeeds_m_s: &[f64],
    pitch_step_rad: f64,
    accel_limit_m_s2: f64,
) -> Vec<CorridorColumn> {
    let n = (PI / pitch_step_rad).round().max(1.0) as usize;
    let step = PI / n as f64;
    airspeeds_m_s
        .iter()
        .map(|&v| {
            let pitches: Vec<f64> = (0..=n).map(|k| -FRAC_PI_2 + step * k as f64).collect();
            let accel: Vec<Option<f64>> = pitches
                .iter()
                .map(|&th| balance(af, v, th).map(|b| b.1))
                .collect();
            // Steady points: on the grid (the hover at rest), or between
            // grid pitches where the acceleration changes sign.
            let mut trim_pitches: Vec<f64> = Vec::new();
            for k in 0..=n {
                match (accel[k], accel.get(k + 1).copied().flatten()) {
                    (Some(a), _) if a.abs() < 1e-12 => trim_pitches.push(pitches[k]),
                    (Some(a0), Some(a1)) if a0.signum() != a1.signum() && a1.abs() >= 1e-12 => {
                        trim_pitches.extend(trim_pitch(
                            af,
                            v,
                            (pitches[k], a0),
                            (pitches[k + 1], a1),
                        ))
                    }
                    _ => {}
                }
            }
            let trims: Vec<CorridorCell> = trim_pitches
                .into_iter()
                .filter_map(|th| cell(af, v, th))
                .collect();
            let inside = |c: &CorridorCell| c.accel_along_m_s2.abs() <= accel_limit_m_s2;
            let mut cells: Vec<CorridorCell> = pitches
                .iter()
                .filter_map(|&th| cell(af, v, th))
                .filter(inside)
                .collect();
            // At cruise the band is narrower than the grid: its trims and
            // edges are found off the grid.
            for t in &trims {
                cells.push(*t);
                for dir in [-1.0, 1.0] {
                    cells.extend(band_edge(af, t, dir * step, accel_limit_m_s2));
                }
            }
            cells.sort_by(|a, b| a.pitch_rad.total_cmp(&b.pitch_rad));
            cells.dedup_by(|a, b| (a.pitch_rad - b.pitch_rad).abs() < 1e-12);
            CorridorColumn {
                airspeed_m_s: v,
                cells,
                trims,
            }
        })
        .collect()
}

/// Along-track acceleration bound of the default corridor (m/s², 0.5 g):
/// the pitch-up transition averages about this from hover to 13 m/s.
pub const DEFAULT_ACCEL_LIMIT_M_S2: f64 = 4.9;

/// The default view's corridor: 0 to 24 m/s in 0.5 m/s, pitch in 0.25°
/// steps (at cruise the band is a fraction of a degree wide).
pub fn default_corridor(af: &Airframe) -> Vec<CorridorColumn> {
    let speeds: Vec<f64> = (0..=48).map(|k| k as f64 * 0.5).collect();
    corridor(af, &speeds, 0.25f64.to_radians(), DEFAULT_ACCEL_LIMIT_M_S2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trim::{hover_trim, level_trim};

    fn af() -> Airframe {
        Airframe::default()
    }

    fn unbounded(v: &[f64], step_deg: f64) -> Vec<CorridorColumn> {
        corridor(&af(), v, step_deg.to_radians(), f64::INFINITY)
    }

    #[test]
    fn a_cell_holds_altitude_and_pitch_within_the_actuator_limits() {
        let a = af();
        for col in unbounded(&[0.0, 6.0, 12.0, 20.0], 5.0) {
            assert!(
                !col.cells.is_empty(),
                "no corridor at {} m/s",
                col.airspeed_m_s
            );
            for c in &col.cells {
                let (r, ax) = accelerations(&a, c.airspeed_m_s, c.pitch_rad, c.delta, c.lambda_rad);
                assert!(r.amax() < 1e-9, "unbalanced cell {c:?}");
                assert!((ax - c.accel_along_m_s2).abs() < 1e-9, "{ax} vs {c:?}");
                assert!(c.delta.abs() <= 1.0 && c.lambda_rad.abs() <= a.tilt_limit_rad);
                assert_eq!(c.delta > 0.0, c.branch == Branch::Pushing, "{c:?}");
            }
        }
    }

    #[test]
    fn its_level_flight_points_are_the_trim_solvers() {
        let a = af();
        for col in unbounded(&[10.0, 12.0, 15.0, 20.0], 1.0) {
            let t = level_trim(&a, col.airspeed_m_s).unwrap();
            let c = col
                .trims
                .iter()
                .find(|c| (c.pitch_rad - t.pitch_rad).abs() < 1e-3)
                .unwrap_or_else(|| panic!("no corridor trim near {t:?} in {:?}", col.trims));
            assert!((c.pitch_rad - t.pitch_rad).abs() < 1e-9, "{c:?} vs {t:?}");
            assert!((c.delta - t.delta).abs() < 1e-9, "{c:?} vs {t:?}");
            assert!((c.lambda_rad - t.lambda_rad).abs() < 1e-8, "{c:?} vs {t:?}");
            assert_eq!(c.branch, Branch::Pushing);
            assert!(c.accel_along_m_s2.abs() < 1e-9);
        }
    }

    #[test]
    fn at_rest_the_steady_point_is_the_nose_down_hover() {
        let a = af();
        let col = &unbounded(&[0.0], 1.0)[0];
        let h = hover_trim(&a).unwrap();
        let hover = col.trims.first().unwrap();
        assert!((hover.pitch_rad - h.pitch_rad).abs() < 1e-12);
        assert!((hover.delta - h.delta).abs() < 1e-12, "{hover:?} vs {h:?}");
        assert_eq!(hover.branch, Branch::Pulling);
        // Tilted from vertical, the pulling thrust holds the altitude but
        // drives the aircraft tail-first: g·cot of the tilt, backward.
        let c = col
            .cells
            .iter()
            .find(|c| (c.pitch_rad + 45f64.to_radians()).abs() < 1e-9)
            .unwrap();
        assert!((c.accel_along_m_s2 + a.gravity_m_s2).abs() < 1e-9, "{c:?}");
    }

    #[test]
    fn the_acceleration_bound_narrows_the_band_toward_cruise() {
        // In slow flight the thrust holds the altitude over a wide pitch
        // range at a moderate acceleration; at cruise the wing's lift and
        // drag grow so fast with α that only a few degrees around the trim
        // stay within 0.5 g.
        let a = af();
        let cols = corridor(
            &a,
            &[1.0, 15.0],
            0.25f64.to_radians(),
            DEFAULT_ACCEL_LIMIT_M_S2,
        );
        let width = |c: &CorridorColumn| {
            let (lo, hi) = c.pitch_range_rad().unwrap();
            hi - lo
        };
        assert!(
            width(&cols[0]) > 20f64.to_radians(),
            "{:?}",
            cols[0].pitch_range_rad()
        );
        assert!(
            width(&cols[1]) < 5f64.to_radians(),
            "{:?}",
            cols[1].pitch_range_rad()
        );
        for c in cols.iter().flat_map(|c| &c.cells) {
            assert!(c.accel_along_m_s2.abs() <= DEFAULT_ACCEL_LIMIT_M_S2);
        }
    }
}
