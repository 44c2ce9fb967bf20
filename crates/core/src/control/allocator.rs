//! Control allocation: angular-acceleration demands onto the virtual inputs
//! u1..u3, by inverting the rotors' moment map about the last command.

use crate::control::mixer::{mix, Virtual};
use crate::dynamics::inertia;
use crate::params::Airframe;
use crate::rotors::rotor_loads;
use nalgebra::{Matrix3, Vector3};

/// Maps angular-acceleration demands onto the virtual inputs u1..u3 by
/// inverting the rotors' moment map (rotors::rotor_loads, J⁻¹) about the
/// last command. Aerodynamic moments are left to the feedback loops.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocator {
    af: Airframe,
    j_inv: Matrix3<f64>,
}

impl Allocator {
    /// The allocator of `af` (its inertia inverted once).
    pub fn new(af: &Airframe) -> Self {
        let j_inv = inertia(af)
            .try_inverse()
            .expect("validated airframe has an invertible inertia");
        Self {
            af: af.clone(),
            j_inv,
        }
    }

    /// Angular acceleration (rad/s², body) produced by the rotors alone.
    pub fn rotor_accel(&self, u: &Virtual) -> Vector3<f64> {
        self.j_inv * rotor_loads(&self.af, &mix(u)).1
    }

    /// ∂(ṗ, q̇, ṙ)/∂(u1, u2, u3) at `u` (central differences; the map is
    /// linear in throttle and smooth in tilt, 1e-6 is far inside both).
    pub fn effectiveness(&self, u: &Virtual) -> Matrix3<f64> {
        let h = 1e-6;
        let mut m = Matrix3::zeros();
        for k in 0..3 {
            let mut up = *u;
            let mut um = *u;
            match k {
                0 => {
                    up.u1 += h;
                    um.u1 -= h;
                }
                1 => {
                    up.u2 += h;
                    um.u2 -= h;
                }
                _ => {
                    up.u3 += h;
                    um.u3 -= h;
                }
            }
            m.set_column(
                k,
                &((self.rotor_accel(&up) - self.rotor_accel(&um)) / (2.0 * h)),
            );
        }
        m
    }

    /// Where both allocations linearise: `u_prev` with the collective `u4`,
    /// clamped into the limits (|u1| ≤ min(|u4| − floor, 1 − |u4|), |u2| ≤
    /// 2λ_max − 0.05, both tilts within λ_max), and the rotor angular
    /// acceleration and its effectiveness there.
    fn linearise(&self, u4: f64, u_prev: &Virtual, motor_floor: f64) -> Linearisation {
        let lim2 = 2.0 * self.af.tilt_limit_rad;
        let u1_max = (u4.abs() - motor_floor).min(1.0 - u4.abs()).max(0.0);
        let u2_max = lim2 - 0.05;
        let mut op = Virtual { u4, ..*u_prev };
        op.u1 = op.u1.clamp(-u1_max, u1_max);
        op.u2 = op.u2.clamp(-u2_max, u2_max);
        op.u3 = op.u3.clamp(-(lim2 - op.u2.abs()), lim2 - op.u2.abs());
        Linearisation {
            a0: self.rotor_accel(&op),
            b: self.effectiveness(&op),
            op,
            max: Limits {
                lim2,
                u1_max,
                u2_max,
            },
        }
    }

    /// The u1..u3 that give rotor angular acceleration `a_des` with
    /// collective throttle `u4`, linearising about `u_prev` (one Newton step
    /// per control period). Priorities when something saturates: pitch (u2)
    /// first, then yaw (u1, kept so that both motors stay between
    /// `motor_floor` and 1 in the sense of `u4`), then roll (u3 re-solved
    /// with the u1 and u2 actually used, so the roll of u1 is cancelled).
    pub fn allocate(
        &self,
        a_des: &Vector3<f64>,
        u4: f64,
        u_prev: &Virtual,
        motor_floor: f64,
    ) -> Virtual {
        let Linearisation { op, a0, b, max } = self.linearise(u4, u_prev, motor_floor);
        let Some(step) = b.try_inverse().map(|inv| inv * (a_des - a0)) else {
            return op;
        };
        if !step.iter().all(|x| x.is_finite()) {
            return op;
        }
        let u2 = (op.u2 + step[1]).clamp(-max.u2_max, max.u2_max);
        let u1 = (op.u1 + step[0]).clamp(-max.u1_max, max.u1_max);
        let u3 = if b[(0, 2)].abs() > 1e-9 {
            op.u3
                + (a_des.x - a0.x - b[(0, 0)] * (u1 - op.u1) - b[(0, 1)] * (u2 - op.u2)) / b[(0, 2)]
        } else {
            op.u3
        };
        let u3_max = max.lim2 - u2.abs();
        Virtual {
            u1,
            u2,
            u3: u3.clamp(-u3_max, u3_max),
            u4,
        }
    }

    /// Like [`Allocator::allocate`], but when the demand does not fit within
    /// the actuator limits the axes are served in strict priority — pitch,
    /// then roll, then yaw — instead of clamping u2 out of the full solve
    /// (which lets a large roll demand corrupt pitch and flips the tilts
    /// from limit to limit). One Newton step about `u_prev`, as `allocate`:
    /// with B the rotor moment map there and t the asked change of rotor
    /// angular acceleration, the limits |u1| ≤ min(|u4| − floor, 1 − |u4|),
    /// |u2| ≤ 2λ_max − 0.05 and both tilts |λ| ≤ λ_max are linear in
    /// (u1, u2, u3), so the step lives in a polytope. Pitch gets the value
    /// of (B Δu)_q closest to t_q over the polytope; roll the one closest to
    /// t_p among the steps that keep that pitch; yaw likewise; the three
    /// values fix Δu = B⁻¹(…). Each range is the extreme of a linear
    /// function over a 3-D polytope, found at its vertices (intersections
    /// of three planes). When the demand fits this is `allocate`'s
    /// unclamped step.
    pub fn allocate_prioritised(
        &self,
        a_des: &Vector3<f64>,
        u4: f64,
        u_prev: &Virtual,
        motor_floor: f64,
    ) -> Allocation {
        let Linearisation { op, a0, b, max } = self.linearise(u4, u_prev, motor_floor);
        let x0 = Vector3::new(op.u1, op.u2, op.u3);
        let held = Allocation {
            u: op,
            predicted: a0,
            shortfall: a_des - a0,
        };
        let t = a_des - a0;
        let Some(b_inv) = b.try_inverse() else {
            return held;
        };
        if !(b_inv.iter().all(|x| x.is_finite()) && t.iter().all(|x| x.is_finite())) {
            return held;
        }
        let finish = |dx: Vector3<f64>| {
            let x = x0 + dx;
            let predicted = a0 + b * dx;
            Allocation {
                u: Virtual {
                    u1: x[0],
                    u2: x[1],
                    u3: x[2],
                    u4,
                },
                predicted,
                shortfall: a_des - predicted,
            }
        };
        // c·Δu ≤ room over Δu = (Δu1, Δu2, Δu3); λ_R = (u3 − u2)/2,
        // λ_L = −(u3 + u2)/2. The room is ≥ 0: Δu = 0 is feasible.
        let limits = [
            (Vector3::new(1.0, 0.0, 0.0), max.u1_max),
            (Vector3::new(-1.0, 0.0, 0.0), max.u1_max),
            (Vector3::new(0.0, 1.0, 0.0), max.u2_max),
            (Vector3::new(0.0, -1.0, 0.0), max.u2_max),
            (Vector3::new(0.0, -1.0, 1.0), max.lim2),
            (Vector3::new(0.0, 1.0, -1.0), max.lim2),
            (Vector3::new(0.0, 1.0, 1.0), max.lim2),
            (Vector3::new(0.0, -1.0, -1.0), max.lim2),
        ];
        let room: Vec<(Vector3<f64>, f64)> = limits
            .iter()
            .map(|(c, h)| (*c, (h - c.dot(&x0)).max(0.0)))
            .collect();
        let dx = b_inv * t;
        if room.iter().all(|(c, r)| c.dot(&dx) <= r + 1e-12) {
            return finish(dx);
        }
        // Lexicographic: pin each axis in turn at its best reachable value.
        let mut pinned: Vec<(Vector3<f64>, f64)> = Vec::with_capacity(3);
        let mut value = Vector3::zeros();
        for axis in [1, 0, 2] {
            let row = b.row(axis).transpose();
            let Some((lo, hi)) = linear_range(&row, &pinned, &room) else {
                return held;
            };
            value[axis] = t[axis].clamp(lo, hi);
            pinned.push((row, value[axis]));
        }
        finish(b_inv * value)
    }
}

/// The range (min, max) of r·x over the polytope {c·x ≤ h} ∩ {e·x = v},
/// from its vertices; None if no vertex is feasible (to 1e-9).
fn linear_range(
    r: &Vector3<f64>,
    equal: &[(Vector3<f64>, f64)],
    below: &[(Vector3<f64>, f64)],
) -> Option<(f64, f64)> {
    let need = 3 - equal.len();
    let mut range: Option<(f64, f64)> = None;
    let mut visit = |planes: &[(Vector3<f64>, f64)]| {
        let a = Matrix3::from_rows(&[
            planes[0].0.transpose(),
            planes[1].0.transpose(),
            planes[2].0.transpose(),
        ]);
        if a.determinant().abs() < 1e-12 {
            return;
        }
        let Some(x) = a
            .lu()
            .solve(&Vector3::new(planes[0].1, planes[1].1, planes[2].1))
        else {
            return;
        };
        let tol = 1e-9;
        if !below.iter().all(|(c, h)| c.dot(&x) <= h + tol) {
            return;
        }
        let y = r.dot(&x);
        range = Some(match range {
            None => (y, y),
            Some((lo, hi)) => (lo.min(y), hi.max(y)),
        });
    };
    let mut planes: Vec<(Vector3<f64>, f64)> = equal.to_vec();
    match need {
        0 => visit(&planes),
        1 => {
            for p in below {
                planes.push(*p);
                visit(&planes);
                planes.pop();
            }
        }
        2 => {
            for (i, p) in below.iter().enumerate() {
                for q in &below[i + 1..] {
                    planes.extend([*p, *q]);
                    visit(&planes);
                    planes.truncate(equal.len());
                }
            }
        }
        _ => {
            for (i, p) in below.iter().enumerate() {
                for (j, q) in below.iter().enumerate().skip(i + 1) {
                    for w in &below[j + 1..] {
                        visit(&[*p, *q, *w]);
                    }
                }
            }
        }
    }
    range
}

/// An allocation's operating point (see `Allocator::linearise`).
struct Linearisation {
    op: Virtual,
    a0: Vector3<f64>,
    b: Matrix3<f64>,
    max: Limits,
}

/// The limits there: 2λ_max, |u1| and |u2|.
#[derive(Clone, Copy)]
struct Limits {
    lim2: f64,
    u1_max: f64,
    u2_max: f64,
}

/// What [`Allocator::allocate_prioritised`] commanded and achieved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation {
    /// The virtual inputs commanded.
    pub u: Virtual,
    /// Rotor angular acceleration the linearised map predicts for `u`.
    pub predicted: Vector3<f64>,
    /// Demand minus `predicted` (rad/s², body axes): what did not fit.
    pub shortfall: Vector3<f64>,
}

/// Shortfall (rad/s²) below which an axis counts as served: far above the
/// round-off of the solve (~1e-14), far below any demand that matters.
pub(crate) const SHORT_TOL: f64 = 1e-6;

impl Allocation {
    /// Whether every axis got what it asked for (to 1e-6 rad/s²).
    pub fn is_met(&self) -> bool {
        self.shortfall.amax() <= SHORT_TOL
    }
}
