//! Reference frames and attitude parameterisations.
//!
//! Earth frame: NED (x north, y east, z down), origin at the take-off point.
//! Body frame: FRD (X_B nose, Y_B right wing, Z_B belly). Attitude is a unit
//! quaternion, scalar first, rotating body vectors into NED (`v_ned = q v_body`).
//!
//! Two Euler sets are provided because each is singular where the other is
//! not: the usual 3-2-1 angles (singular at θ = ±90°, i.e. in hover) and the
//! paper's *vertical* Euler angles, a 1-2-3 sequence from the nose-down
//! attitude (singular in level flight).

use crate::fastmath::fast_atan2;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use std::f64::consts::FRAC_PI_4;

/// 3-2-1 Euler angles (rad): roll φ about X, pitch θ about Y, yaw ψ about Z.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Euler {
    /// Roll φ about X (rad).
    pub roll: f64,
    /// Pitch θ about Y (rad).
    pub pitch: f64,
    /// Yaw ψ about Z (rad).
    pub yaw: f64,
}

/// The paper's vertical Euler angles (rad), defined by
/// `q = q_nd ⊗ q_x(phi_v) ⊗ q_y(theta_v) ⊗ q_z(psi_v)`.
///
/// `phi_v` is the heading while hovering; `+theta_v` tilts the thrust toward
/// -x (north of the heading frame), `+psi_v` toward -y.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VerticalEuler {
    /// Heading while hovering (rad).
    pub phi_v: f64,
    /// Tilt of the thrust toward -x of the heading frame (rad).
    pub theta_v: f64,
    /// Tilt of the thrust toward -y of the heading frame (rad).
    pub psi_v: f64,
}

/// The nose-down hover attitude: a -90° rotation about Y_B.
pub fn q_nose_down() -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(FRAC_PI_4.cos(), 0.0, -FRAC_PI_4.sin(), 0.0))
}

fn qx(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new((a / 2.0).cos(), (a / 2.0).sin(), 0.0, 0.0))
}
fn qy(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new((a / 2.0).cos(), 0.0, (a / 2.0).sin(), 0.0))
}
fn qz(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new((a / 2.0).cos(), 0.0, 0.0, (a / 2.0).sin()))
}

/// Quaternion from 3-2-1 Euler angles: `q = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ)`.
pub fn quat_from_euler(e: Euler) -> UnitQuaternion<f64> {
    qz(e.yaw) * qy(e.pitch) * qx(e.roll)
}

/// 3-2-1 Euler angles of a body→NED quaternion. At θ = ±90° exactly the
/// roll/yaw split is arbitrary; roll is then set to 0.
pub fn euler_from_quat(q: &UnitQuaternion<f64>) -> Euler {
    let r = q.to_rotation_matrix().into_inner();
    euler_from_matrix(&r)
}

fn euler_from_matrix(r: &Matrix3<f64>) -> Euler {
    let cos_pitch = norm2(r[(2, 1)], r[(2, 2)]);
    let pitch = fast_atan2(-r[(2, 0)], cos_pitch);
    let (roll, sc_roll) = if cos_pitch < 1e-12 {
        (0.0, (0.0, 1.0))
    } else {
        (
            fast_atan2(r[(2, 1)], r[(2, 2)]),
            (r[(2, 1)] / cos_pitch, r[(2, 2)] / cos_pitch),
        )
    };
    // Yaw from what remains once roll and pitch are taken out, so the three
    // angles always rebuild the rotation, even next to gimbal lock. The
    // sines and cosines of atan2(y, x) are y/ρ and x/ρ: no trigonometry.
    let n = norm2(r[(2, 0)], cos_pitch);
    let rest = r * (rot_y(-r[(2, 0)] / n, cos_pitch / n) * rot_x(sc_roll.0, sc_roll.1)).transpose();
    Euler {
        roll,
        pitch,
        yaw: fast_atan2(rest[(1, 0)], rest[(0, 0)]),
    }
}

/// Rotation about x by the angle of sine `s` and cosine `c`.
fn rot_x(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
/// Rotation about y by the angle of sine `s` and cosine `c`.
fn rot_y(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Quaternion from vertical Euler angles.
pub fn quat_from_vertical(v: VerticalEuler) -> UnitQuaternion<f64> {
    q_nose_down() * qx(v.phi_v) * qy(v.theta_v) * qz(v.psi_v)
}

/// Vertical Euler angles of a body→NED quaternion (§4 of the model):
/// `φ_v = atan2(-R23, -R13)`, `θ_v = asin(R33)`, `ψ_v = atan2(-R32, R31)`.
/// At θ_v = ±90° (level flight) φ_v is set to 0.
pub fn vertical_from_quat(q: &UnitQuaternion<f64>) -> VerticalEuler {
    let r = q.to_rotation_matrix().into_inner();
    let c = norm2(r[(0, 2)], r[(1, 2)]);
    let c_theta = norm2(r[(2, 0)], r[(2, 1)]);
    let theta_v = fast_atan2(r[(2, 2)], c_theta);
    let (phi_v, sc_phi) = if c < 1e-12 {
        (0.0, (0.0, 1.0))
    } else {
        (
            fast_atan2(-r[(1, 2)], -r[(0, 2)]),
            (-r[(1, 2)] / c, -r[(0, 2)] / c),
        )
    };
    // ψ_v from Rz(ψ_v) = (Rnd Rx Ry)ᵀ R, so the angles rebuild R exactly
    // (sines and cosines from the entries, as in `euler_from_matrix`).
    let rnd = q_nose_down().to_rotation_matrix().into_inner();
    let n = norm2(r[(2, 2)], c_theta);
    let rest =
        (rnd * rot_x(sc_phi.0, sc_phi.1) * rot_y(r[(2, 2)] / n, c_theta / n)).transpose() * r;
    VerticalEuler {
        phi_v,
        theta_v,
        psi_v: fast_atan2(rest[(1, 0)], rest[(0, 0)]),
    }
}

/// √(a² + b²) for rotation-matrix entries (|a|, |b| ≤ 1: no overflow, so
/// libm's slower `hypot` is not needed).
fn norm2(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

/// Wraps an angle into (-π, π].
pub fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut x = (a + PI).rem_euclid(TAU) - PI;
    if x <= -PI {
        x += TAU;
    }
    x
}

/// Angle (rad) between the nose axis X_B and straight down: 0 when hovering
/// nose down, π/2 in level flight.
pub fn nose_tilt_from_down(q: &UnitQuaternion<f64>) -> f64 {
    let nose_ned = q * Vector3::x();
    nose_ned.z.clamp(-1.0, 1.0).acos()
}

/// Rotation vector (rad, body axes) that takes attitude `q` to `q_ref`:
/// the small-angle attitude error, non-singular everywhere (it takes the
/// shorter way round).
pub fn attitude_error_body(q: &UnitQuaternion<f64>, q_ref: &UnitQuaternion<f64>) -> Vector3<f64> {
    let mut qe = q.inverse() * q_ref;
    if qe.w < 0.0 {
        qe = UnitQuaternion::new_unchecked(-qe.into_inner());
    }
    qe.scaled_axis()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same_rotation(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, tol: f64) -> bool {
        // Component distance up to the double cover (acos-based angles lose
        // precision near zero).
        let (a, b) = (a.coords, b.coords);
        (a - b).norm().min((a + b).norm()) < tol
    }

    #[test]
    fn nose_down_points_the_nose_down() {
        let nose = q_nose_down() * Vector3::x();
        assert!((nose - Vector3::z()).norm() < 1e-15);
        let e = euler_from_quat(&q_nose_down());
        assert!((e.pitch + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    /// Every (middle angle, two outer angles) of a grid round-trips
    /// through the quaternion: the rotation always, the angles (as
    /// `[middle, outer 1, outer 2]`) while the conditioning allows (error ~
    /// eps / cos(middle)). The middle angles are regular values and ones
    /// 3e-8, 1e-4 and 3e-9 rad from the singularity at ±π/2 (gimbal lock
    /// of the 3-2-1 set, level flight of the vertical one).
    fn assert_round_trips<A: Copy + std::fmt::Debug>(
        make: impl Fn([f64; 3]) -> A,
        angles: impl Fn(&A) -> [f64; 3],
        to_q: impl Fn(A) -> UnitQuaternion<f64>,
        from_q: impl Fn(&UnitQuaternion<f64>) -> A,
    ) {
        let h = std::f64::consts::FRAC_PI_2;
        let middle = [-h + 3e-8, -1.5, -0.7, 0.0, 0.3, 1.2, h - 1e-4, h - 3e-9];
        let outer_1 = [-3.0, -1.0, 0.0, 0.5, 2.9];
        let outer_2 = [-3.1, -0.4, 0.0, 1.0, 3.0];
        for &mid in &middle {
            for &a in &outer_1 {
                for &b in &outer_2 {
                    let x = make([mid, a, b]);
                    let q = to_q(x);
                    let back = from_q(&q);
                    assert!(same_rotation(&to_q(back), &q, 1e-9), "{x:?} -> {back:?}");
                    if mid.cos() > 1e-3 {
                        let [m2, a2, b2] = angles(&back);
                        assert!((m2 - mid).abs() < 1e-9, "{x:?} {back:?}");
                        assert!(wrap_pi(a2 - a).abs() < 1e-9, "{x:?} {back:?}");
                        assert!(wrap_pi(b2 - b).abs() < 1e-9, "{x:?} {back:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn euler_round_trips_everywhere_including_near_gimbal_lock() {
        assert_round_trips(
            |[pitch, roll, yaw]| Euler { roll, pitch, yaw },
            |e| [e.pitch, e.roll, e.yaw],
            quat_from_euler,
            euler_from_quat,
        );
        // Exactly at the singularity the rotation is still recovered.
        let q = quat_from_euler(Euler {
            roll: 0.4,
            pitch: -std::f64::consts::FRAC_PI_2,
            yaw: 1.1,
        });
        let back = euler_from_quat(&q);
        assert!(same_rotation(&quat_from_euler(back), &q, 1e-7));
    }

    #[test]
    fn vertical_euler_round_trips_including_near_level_flight() {
        assert_round_trips(
            |[theta_v, phi_v, psi_v]| VerticalEuler {
                phi_v,
                theta_v,
                psi_v,
            },
            |v| [v.theta_v, v.phi_v, v.psi_v],
            quat_from_vertical,
            vertical_from_quat,
        );
        // Level flight is the vertical set's singularity; hover is regular.
        let level = quat_from_euler(Euler {
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.5,
        });
        let back = vertical_from_quat(&level);
        assert!((back.theta_v.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-7);
        assert!(same_rotation(&quat_from_vertical(back), &level, 1e-6));
    }

    #[test]
    fn vertical_angles_tilt_thrust_as_documented() {
        // Thrust in hover points along -X_B.
        let thrust_dir = |v: VerticalEuler| quat_from_vertical(v) * -Vector3::x();
        let t = thrust_dir(VerticalEuler {
            theta_v: 0.1,
            ..Default::default()
        });
        assert!(t.x < -0.09 && t.z < -0.99);
        let t = thrust_dir(VerticalEuler {
            psi_v: 0.1,
            ..Default::default()
        });
        assert!(t.y < -0.09 && t.z < -0.99);
        // φ_v is a heading: the wing's right tip turns from east toward south.
        let right = quat_from_vertical(VerticalEuler {
            phi_v: 0.3,
            ..Default::default()
        }) * Vector3::y();
        assert!((right - Vector3::new(-(0.3f64).sin(), 0.3f64.cos(), 0.0)).norm() < 1e-12);
    }

    #[test]
    fn euler_sets_agree_in_between() {
        // A 45° nose-down attitude is regular in both sets.
        let q = quat_from_euler(Euler {
            roll: 0.1,
            pitch: -0.8,
            yaw: 0.2,
        });
        let v = vertical_from_quat(&q);
        assert!(same_rotation(&quat_from_vertical(v), &q, 1e-12));
    }

    #[test]
    fn attitude_error_is_regular_at_minus_90() {
        let q = q_nose_down();
        let q_ref = quat_from_euler(Euler {
            roll: 0.0,
            pitch: -1.4,
            yaw: 0.0,
        });
        let e = attitude_error_body(&q, &q_ref);
        assert!((e - Vector3::new(0.0, std::f64::consts::FRAC_PI_2 - 1.4, 0.0)).norm() < 1e-12);
        assert!(attitude_error_body(&q, &q).norm() < 1e-15);
    }

    #[test]
    fn wrap_pi_range() {
        assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(-std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(0.5) - 0.5).abs() < 1e-15);
    }
}
