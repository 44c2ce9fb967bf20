//! Lift and drag over the whole angle-of-attack range, from the true
//! air-relative velocity (wind included).
//!
//! The paper linearises around level flight (V ≈ u, α ≈ θ); the simulator
//! uses the true V and α so hover, descent and the transition dive are
//! modelled too (vskye-model.md §2).

use crate::frames::wrap_pi;
use crate::params::Airframe;
use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

/// Below this airspeed (m/s) the aerodynamic force is taken as zero.
pub const MIN_AIRSPEED_M_S: f64 = 0.1;

/// Lift coefficient over α ∈ (-π, π] (rad).
pub fn lift_coefficient(af: &Airframe, alpha: f64) -> f64 {
    cl_wrapped(af.alpha_stall_deg.to_radians(), af.cl_max(), wrap_pi(alpha))
}

/// C_L for α already in (-π, π], stall angle `a_s` (rad), peak `cl_max`.
fn cl_wrapped(a_s: f64, cl_max: f64, a: f64) -> f64 {
    if a.abs() <= a_s {
        cl_max * (FRAC_PI_2 / a_s * a).sin()
    } else if a.abs() <= FRAC_PI_2 {
        let t = (a.abs() - a_s) / (FRAC_PI_2 - a_s);
        a.signum() * cl_max * (1.0 - 3.0 * t * t + 2.0 * t * t * t)
    } else {
        // Flow from behind: flat-plate symmetry about 90°.
        let mirrored = if a > 0.0 { PI - a } else { -PI - a };
        -cl_wrapped(a_s, cl_max, mirrored)
    }
}

/// Drag coefficient: the paper's polar plus a flat-plate broadside term.
pub fn drag_coefficient(af: &Airframe, alpha: f64) -> f64 {
    // atan2 already returns α in (-π, π].
    let cl = cl_wrapped(af.alpha_stall_deg.to_radians(), af.cl_max(), alpha);
    let s = alpha.sin();
    af.cd0 + af.k_induced * cl * cl + af.cd90 * s * s
}

/// Air data and aerodynamic loads at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AeroState {
    /// Air-relative velocity in body axes (m/s).
    pub v_air_body: Vector3<f64>,
    /// Airspeed |v_air| (m/s).
    pub airspeed: f64,
    /// Angle of attack atan2(w_a, u_a) (rad).
    pub alpha: f64,
    /// Sideslip asin(v_a / V) (rad).
    pub beta: f64,
    /// Lift magnitude (N, signed with C_L).
    pub lift_n: f64,
    /// Drag magnitude (N, ≥ 0).
    pub drag_n: f64,
    /// Aerodynamic force in body axes (N).
    pub force_body: Vector3<f64>,
    /// Aerodynamic moment about the CG in body axes (N·m).
    pub moment_body: Vector3<f64>,
}

/// Aerodynamic force and moment for body velocity `v_body`, attitude
/// `q_body_to_ned` and wind `wind_ned` (m/s, NED), with the air data.
pub fn aero_loads(
    af: &Airframe,
    v_body: &Vector3<f64>,
    q_body_to_ned: &UnitQuaternion<f64>,
    wind_ned: &Vector3<f64>,
) -> AeroState {
    let v_air_body = v_body - q_body_to_ned.inverse_transform_vector(wind_ned);
    let mut out = aero_from_air_velocity(af, &v_air_body);
    if out.airspeed >= MIN_AIRSPEED_M_S {
        out.beta = (v_air_body.y / out.airspeed).clamp(-1.0, 1.0).asin();
    }
    out
}

/// Loads from the air-relative velocity in body axes. The hot path of the
/// integrator: one atan2 and one sine; sin α and cos α come from the
/// velocity components (sideslip β is left at 0 here).
pub fn aero_from_air_velocity(af: &Airframe, v_air_body: &Vector3<f64>) -> AeroState {
    let airspeed = v_air_body.norm();
    let alpha = fast_atan2(v_air_body.z, v_air_body.x);
    let mut out = AeroState {
        v_air_body: *v_air_body,
        airspeed,
        alpha,
        ..Default::default()
    };
    if airspeed < MIN_AIRSPEED_M_S {
        return out;
    }
    let v_xz = (v_air_body.x * v_air_body.x + v_air_body.z * v_air_body.z).sqrt();
    let (sin_a, cos_a) = if v_xz > 0.0 {
        (v_air_body.z / v_xz, v_air_body.x / v_xz)
    } else {
        (0.0, 1.0)
    };
    let qbar_s = 0.5 * af.air_density * airspeed * airspeed * af.wing_area_m2;
    // atan2 already returns α in (-π, π].
    let cl = cl_wrapped(af.alpha_stall_deg.to_radians(), af.cl_max(), alpha);
    let cd = af.cd0 + af.k_induced * cl * cl + af.cd90 * sin_a * sin_a;
    out.lift_n = qbar_s * cl;
    out.drag_n = qbar_s * cd;
    let lift_dir = Vector3::new(sin_a, 0.0, -cos_a);
    out.force_body = -out.drag_n * v_air_body / airspeed + out.lift_n * lift_dir;
    // r_AC × F with r_AC = (−x_AC, 0, 0).
    let f = out.force_body;
    out.moment_body = Vector3::new(0.0, af.x_ac_m * f.z, -af.x_ac_m * f.y);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lift_curve_shape() {
        let af = Airframe::default();
        let eps = 1e-6;
        // Slope at zero is C_Lα.
        let slope = (lift_coefficient(&af, eps) - lift_coefficient(&af, -eps)) / (2.0 * eps);
        assert!((slope - af.cl_alpha_per_rad).abs() < 1e-6, "{slope}");
        // Peak at stall.
        let a_s = af.alpha_stall_deg.to_radians();
        assert!((lift_coefficient(&af, a_s) - af.cl_max()).abs() < 1e-12);
        assert!((af.cl_max() - 0.4444).abs() < 1e-3);
        // Odd in α.
        for a in [-3.0, -1.0, -0.1, 0.05, 0.9, 2.5] {
            assert!((lift_coefficient(&af, a) + lift_coefficient(&af, -a)).abs() < 1e-12);
        }
        assert_eq!(lift_coefficient(&af, FRAC_PI_2), 0.0);
    }

    #[test]
    fn coefficients_are_continuous_at_the_breakpoints() {
        let af = Airframe::default();
        let a_s = af.alpha_stall_deg.to_radians();
        let h = 1e-9;
        for &a in &[a_s, -a_s, FRAC_PI_2, -FRAC_PI_2, PI, -PI] {
            for f in [lift_coefficient, drag_coefficient] {
                let below = f(&af, a - h);
                let above = f(&af, a + h);
                assert!(
                    (below - above).abs() < 1e-7,
                    "jump at {a}: {below} vs {above}"
                );
            }
        }
    }

    #[test]
    fn drag_opposes_air_velocity_and_lift_is_perpendicular() {
        let af = Airframe::default();
        let q = UnitQuaternion::identity();
        let v = Vector3::new(15.0, 1.0, 0.7);
        let a = aero_loads(&af, &v, &q, &Vector3::zeros());
        let lift_dir = Vector3::new(a.alpha.sin(), 0.0, -a.alpha.cos());
        assert!(lift_dir.dot(&Vector3::new(v.x, 0.0, v.z)).abs() < 1e-12);
        let drag_part = a.force_body - a.lift_n * lift_dir;
        assert!((drag_part.normalize() + v.normalize()).norm() < 1e-12);
        // Wind equal to the motion gives no air load.
        let still = aero_loads(&af, &v, &q, &v);
        assert_eq!(still.force_body, Vector3::zeros());
    }

    #[test]
    fn pitching_moment_is_minus_x_ac_times_lift_at_small_alpha() {
        let af = Airframe::default();
        let a = aero_loads(
            &af,
            &Vector3::new(15.0, 0.0, 0.5),
            &UnitQuaternion::identity(),
            &Vector3::zeros(),
        );
        let my_small = -af.x_ac_m * a.lift_n * a.alpha.cos() - af.x_ac_m * a.drag_n * a.alpha.sin();
        assert!(
            (a.moment_body.y - my_small).abs() < 1e-9,
            "{} vs {}",
            a.moment_body.y,
            my_small
        );
    }
}

/// atan2 with the Cephes range reduction and rational approximation
/// (relative error ~1e-16, like libm's), without libm's special-case and
/// multi-precision paths: it runs four times per RK4 step.
#[inline]
pub fn fast_atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_4, PI};
    if x == 0.0 && y == 0.0 {
        return if x.is_sign_negative() {
            PI.copysign(y)
        } else {
            0.0f64.copysign(y)
        };
    }
    if !(x.is_finite() && y.is_finite()) {
        return y.atan2(x);
    }
    let (ax, ay) = (x.abs(), y.abs());
    // atan of ratio in [0, 1], then fold into the octant.
    let (num, den, swap) = if ay > ax {
        (ax, ay, true)
    } else {
        (ay, ax, false)
    };
    let z = num / den;
    // Cephes atan on [0, 1]: reduce about tan(π/8), rational P/Q of degree 4/5.
    let (base, arg) = if z > 0.66 {
        (FRAC_PI_4, (z - 1.0) / (z + 1.0))
    } else {
        (0.0, z)
    };
    let zz = arg * arg;
    let p = (((-8.750_608_600_031_904e-1 * zz - 1.615_753_718_733_365_2e1) * zz
        - 7.500_855_792_314_705e1)
        * zz
        - 1.228_866_684_490_136_1e2)
        * zz
        - 6.485_021_904_942_025e1;
    let q = ((((zz + 2.485_846_490_142_306_4e1) * zz + 1.650_270_098_316_988_6e2) * zz
        + 4.328_810_604_912_903e2)
        * zz
        + 4.853_903_996_359_137e2)
        * zz
        + 1.945_506_571_482_614e2;
    let mut r = base + arg + arg * zz * p / q;
    if swap {
        r = std::f64::consts::FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    r.copysign(y)
}

#[cfg(test)]
mod fast_math_tests {
    use super::*;

    #[test]
    fn fast_atan2_agrees_with_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            let a = -3.2 + 6.4 * i as f64 / 1999.0;
            for r in [1e-6, 0.3, 1.0, 17.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((fast_atan2(y, x) - y.atan2(x)).abs());
            }
        }
        for (y, x) in [
            (0.0, 1.0),
            (0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1e-300, 1.0),
            (1.0, 1e-300),
            (-0.0, -1.0),
        ] {
            worst = worst.max((fast_atan2(y, x) - f64::atan2(y, x)).abs());
        }
        assert!(worst < 1e-15, "{worst:e}");
    }
}
