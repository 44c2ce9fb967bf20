//! Lift and drag over the whole angle-of-attack range, from the true
//! air-relative velocity (wind included).
//!
//! The paper linearises around level flight (V ≈ u, α ≈ θ); the simulator
//! uses the true V and α so hover, descent and the transition dive are
//! modelled too (vskye-model.md §2).

use crate::fastmath::{atan2_quadrant_pair, fast_atan2, sin_quadrant};
use crate::frames::wrap_pi;
use crate::params::Airframe;
use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

/// Below this airspeed (m/s) the aerodynamic force is taken as zero.
pub(crate) const MIN_AIRSPEED_M_S: f64 = 0.1;

/// Lift coefficient over α ∈ (-π, π] (rad).
pub fn lift_coefficient(af: &Airframe, alpha: f64) -> f64 {
    AeroCoeffs::new(af).cl(wrap_pi(alpha))
}

/// Drag coefficient: the paper's polar plus a flat-plate broadside term.
pub fn drag_coefficient(af: &Airframe, alpha: f64) -> f64 {
    let c = AeroCoeffs::new(af);
    let s = alpha.sin();
    c.cd(c.cl(wrap_pi(alpha)), s * s)
}

/// The airframe's aerodynamic constants folded once (stall angle in
/// radians, the sine's frequency, ½ρS), so the integrator's four
/// evaluations per step do no unit conversions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AeroCoeffs {
    /// Stall angle α_s (rad).
    alpha_stall: f64,
    /// π/2 / α_s: C_L = C_Lmax sin(k α) reaches its peak at α_s.
    k: f64,
    /// The post-stall blend C_Lmax (1 − 3t² + 2t³), t = (|α| − α_s) /
    /// (π/2 − α_s), as w² (c2 + c3 w) in w = π/2 − |α| (exactly zero at
    /// 90°, two operations deep).
    c2: f64,
    c3: f64,
    cl_max: f64,
    cd0: f64,
    k_induced: f64,
    cd90: f64,
    /// ½ ρ S (kg/m).
    half_rho_s: f64,
    x_ac_m: f64,
    /// Lateral CG offset (m): the aerodynamic centre is at y = −cg_y_m.
    cg_y_m: f64,
}

/// Air data and loads of one evaluation (hot path; see `AeroState`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct AeroPoint {
    /// Airspeed (m/s).
    pub airspeed: f64,
    /// Lift (N).
    pub lift_n: f64,
    /// Drag (N).
    pub drag_n: f64,
    /// Force in body axes (N).
    pub force_body: [f64; 3],
    /// Moment about the CG in body axes (N·m).
    pub moment_body: [f64; 3],
}

impl AeroCoeffs {
    /// The coefficients of `af`, folded once.
    pub fn new(af: &Airframe) -> Self {
        let alpha_stall = af.alpha_stall_deg.to_radians();
        let cl_max = af.cl_max();
        let inv_span = 1.0 / (FRAC_PI_2 - alpha_stall);
        Self {
            alpha_stall,
            k: FRAC_PI_2 / alpha_stall,
            c2: 3.0 * cl_max * inv_span * inv_span,
            c3: -2.0 * cl_max * inv_span * inv_span * inv_span,
            cl_max,
            cd0: af.cd0,
            k_induced: af.k_induced,
            cd90: af.cd90,
            half_rho_s: 0.5 * af.air_density * af.wing_area_m2,
            x_ac_m: af.x_ac_m,
            cg_y_m: af.cg_y_m,
        }
    }

    /// The same coefficients giving `k` times the loads (the integrator
    /// uses 1/m, for specific force).
    pub fn scaled(mut self, k: f64) -> Self {
        self.half_rho_s *= k;
        self
    }

    /// C_L for α in (-π, π]: odd in α; a sine up to the stall, a smooth
    /// cubic down to zero at 90°, and for flow from behind the flat-plate
    /// mirror image about 90° (C_L(α) = −C_L(π − α)).
    #[inline(always)]
    pub fn cl(&self, alpha: f64) -> f64 {
        let a = alpha.abs();
        let behind = a > FRAC_PI_2;
        let m = if behind { PI - a } else { a };
        self.signed_cl((m, FRAC_PI_2 - m), behind != (alpha < 0.0))
    }

    /// C_L from the angle `m` ∈ [0, π/2] between the air velocity and the
    /// chord line (either direction) and its complement `w` = π/2 − m,
    /// negated when `negative`.
    ///
    /// The sign goes on the factor that is ready first (C_Lmax, w²)
    /// rather than on the product: −(a b) = (−a) b bit for bit, as IEEE
    /// rounding is symmetric in sign, and this keeps the negation off the
    /// dependency chain.
    #[inline(always)]
    fn signed_cl(&self, (m, w): (f64, f64), negative: bool) -> f64 {
        let sign = |x: f64| if negative { -x } else { x };
        if m <= self.alpha_stall {
            sign(self.cl_max) * sin_quadrant(self.k * m)
        } else {
            sign(w * w) * (self.c2 + self.c3 * w)
        }
    }

    /// C_D from C_L and sin²α.
    #[inline(always)]
    pub fn cd(&self, cl: f64, sin2_alpha: f64) -> f64 {
        self.cd0 + self.k_induced * cl * cl + self.cd90 * sin2_alpha
    }

    /// Below `MIN_AIRSPEED_M_S`, where `loads` are zero (compared squared:
    /// the calm case, common in a hover, needs no square root).
    #[inline(always)]
    pub fn is_calm(&self, [ux, uy, uz]: [f64; 3]) -> bool {
        ux * ux + uz * uz + uy * uy < MIN_AIRSPEED_M_S * MIN_AIRSPEED_M_S
    }

    /// Loads from the air-relative velocity in body axes (m/s). One
    /// quadrant atan, one sine (pre-stall only) and two square roots;
    /// sin α and cos α come from the velocity components. Below
    /// `MIN_AIRSPEED_M_S` the air exerts nothing.
    #[inline(always)]
    pub fn loads(&self, v_air_body: [f64; 3]) -> AeroPoint {
        if self.is_calm(v_air_body) {
            let [ux, uy, uz] = v_air_body;
            return AeroPoint {
                airspeed: (ux * ux + uz * uz + uy * uy).sqrt(),
                ..Default::default()
            };
        }
        self.loads_moving(v_air_body)
    }

    /// `loads` for air that is not calm (`is_calm` false).
    #[inline(always)]
    pub fn loads_moving(&self, v_air_body: [f64; 3]) -> AeroPoint {
        let [ux, uy, uz] = v_air_body;
        let vxz2 = ux * ux + uz * uz;
        let v2 = vxz2 + uy * uy;
        let airspeed = v2.sqrt();
        let (sin_a, cos_a) = if vxz2 > 0.0 {
            let inv = 1.0 / vxz2.sqrt();
            (uz * inv, ux * inv)
        } else {
            (0.0, 1.0)
        };
        // C_L needs only the folded angle and the two signs, which saves
        // atan2's unfolding on the critical path.
        let cl = self.signed_cl(atan2_quadrant_pair(uz, ux), (ux < 0.0) != (uz < 0.0));
        let cd = self.cd(cl, sin_a * sin_a);
        let qbar_s = self.half_rho_s * v2;
        let lift_n = qbar_s * cl;
        let drag_n = qbar_s * cd;
        // Drag along −v_air (D / V = ½ρS C_D V), lift ⟂ in the x-z plane.
        let d_per_v = (self.half_rho_s * airspeed) * cd;
        let force_body = [
            cl * (qbar_s * sin_a) - d_per_v * ux,
            -d_per_v * uy,
            -(cl * (qbar_s * cos_a)) - d_per_v * uz,
        ];
        // r_AC × F with r_AC = (−x_AC, −cg_y, 0); the lateral terms only
        // when the CG is off the midplane, so the nominal sums keep their bits.
        let mut moment_body = [
            0.0,
            self.x_ac_m * force_body[2],
            -self.x_ac_m * force_body[1],
        ];
        if self.cg_y_m != 0.0 {
            moment_body[0] = -self.cg_y_m * force_body[2];
            moment_body[2] += self.cg_y_m * force_body[0];
        }
        AeroPoint {
            airspeed,
            lift_n,
            drag_n,
            force_body,
            moment_body,
        }
    }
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
pub(crate) fn aero_loads(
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

/// Loads from the air-relative velocity in body axes (sideslip β is left
/// at 0 here).
pub(crate) fn aero_from_air_velocity(af: &Airframe, v_air_body: &Vector3<f64>) -> AeroState {
    let p = AeroCoeffs::new(af).loads([v_air_body.x, v_air_body.y, v_air_body.z]);
    AeroState {
        v_air_body: *v_air_body,
        airspeed: p.airspeed,
        alpha: fast_atan2(v_air_body.z, v_air_body.x),
        beta: 0.0,
        lift_n: p.lift_n,
        drag_n: p.drag_n,
        force_body: p.force_body.into(),
        moment_body: p.moment_body.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The integrator's folded evaluation (`loads`) against the coefficient
    /// laws the other tests check, all round the circle and with sideslip:
    /// the two are separate code, so this is what ties the flight to them.
    #[test]
    fn folded_loads_follow_the_coefficient_laws() {
        let af = Airframe::default();
        let c = AeroCoeffs::new(&af);
        let mut checked = 0;
        for i in 0..7200 {
            let alpha = -PI + (i as f64 + 0.5) * (2.0 * PI / 7200.0);
            for (speed, uy) in [(0.5, 0.0), (15.0, 0.0), (15.0, 4.0), (40.0, -10.0)] {
                let v = [speed * alpha.cos(), uy, speed * alpha.sin()];
                let p = c.loads(v);
                let q = 0.5 * af.air_density * af.wing_area_m2 * p.airspeed * p.airspeed;
                let (cl, cd) = (p.lift_n / q, p.drag_n / q);
                let (cl_ref, cd_ref) = (lift_coefficient(&af, alpha), drag_coefficient(&af, alpha));
                assert!(
                    (cl - cl_ref).abs() < 1e-13 && (cd - cd_ref).abs() < 1e-13,
                    "α {alpha}: C_L {cl} vs {cl_ref}, C_D {cd} vs {cd_ref}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 4 * 7200);
    }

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
