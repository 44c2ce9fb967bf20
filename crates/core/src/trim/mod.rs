//! Trim points and linearised SISO models (paper §5.1, eqs. 84-91).
//!
//! Everything here is computed from the real non-linear model
//! ([`dynamics::derivative`](crate::dynamics::derivative)) by Newton
//! iteration and central finite differences, never from hand-simplified
//! equations, so the numbers follow any airframe override.
//!
//! - [`hover_trim`] / [`level_trim`]: equilibria (nose-down hover; wings-level
//!   flight heading north at a given airspeed, no wind).
//! - [`linearise`]: `ẋ = A x + B u` about a trim, with a 12-state
//!   perturbation (NED position, body velocity, a body-axis rotation vector
//!   for the attitude, body rates) and the virtual inputs u1..u4 of the mixer.
//! - [`TransferFunction`]: one input, one output, the other loops open,
//!   `C (sI - A)⁻¹ B` reduced to its minimal realisation, with near
//!   pole/zero cancellations removed so it prints readably.

use crate::aerodynamics::aero_loads;
use crate::control::{mix, unmix, Virtual};
use crate::dynamics::{derivative, State};
use crate::frames::{euler_from_quat, quat_from_euler, vertical_from_quat, wrap_pi, Euler};
use crate::params::Airframe;
use crate::rotors::Actuators;
use nalgebra::{Complex, Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

mod corridor;
mod linearise;

pub use corridor::*;

pub use crate::linear::*;
pub use linearise::*;

/// Number of perturbation states: δp (3), δv (3), δattitude (3), δω (3).
pub const NX: usize = 12;
/// Number of virtual inputs u1..u4.
pub const NU: usize = 4;

/// A trimmed (equilibrium) flight condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimPoint {
    /// Airspeed (m/s); 0 in hover.
    pub airspeed_m_s: f64,
    /// 3-2-1 pitch θ (rad): −π/2 in hover, = α in level flight.
    pub pitch_rad: f64,
    /// Angle of attack (rad); 0 in hover, where there is no airflow.
    pub alpha_rad: f64,
    /// Collective tilt λ_R = λ_L (rad).
    pub lambda_rad: f64,
    /// Throttle δ_R = δ_L (< 0 pulling in hover, > 0 pushing in flight).
    pub delta: f64,
    /// The equilibrium state (at the NED origin, heading north).
    pub state: State,
    /// The equilibrium actuator positions.
    pub actuators: Actuators,
    /// Largest |component| of v̇ (m/s²) and ω̇ (rad/s²) left at the trim.
    pub residual: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

impl TrimPoint {
    /// The trim as virtual inputs.
    pub fn virtual_inputs(&self) -> Virtual {
        unmix(&self.actuators)
    }

    /// Total thrust magnitude (N).
    pub fn thrust_n(&self, af: &Airframe) -> f64 {
        2.0 * af.k_thrust_n * self.delta.abs()
    }

    /// Lift and drag (N) at the trim; zero in hover.
    pub fn lift_drag_n(&self, af: &Airframe) -> (f64, f64) {
        let a = aero_loads(
            af,
            &self.state.v_body,
            &self.state.attitude(),
            &Vector3::zeros(),
        );
        (a.lift_n, a.drag_n)
    }

    /// The same trim at another position (NED, m).
    pub fn state_at(&self, p_ned: Vector3<f64>) -> State {
        State {
            p_ned,
            ..self.state
        }
    }
}

/// Trim unknowns x = (θ, λ, δ) → (state, actuators), flying north with the
/// flight path level (γ = 0, so α = θ when V > 0).
fn trim_condition(airspeed: f64, x: &Vector3<f64>) -> (State, Actuators) {
    let (theta, lambda, delta) = (x[0], x[1], x[2]);
    let q = quat_from_euler(Euler {
        roll: 0.0,
        pitch: theta,
        yaw: 0.0,
    });
    let state = State {
        p_ned: Vector3::zeros(),
        v_body: airspeed * Vector3::new(theta.cos(), 0.0, theta.sin()),
        q: q.into_inner(),
        w_body: Vector3::zeros(),
    };
    let act = Actuators {
        delta_r: delta,
        delta_l: delta,
        lambda_r: lambda,
        lambda_l: lambda,
    };
    (state, act)
}

/// Residual used by the trim: the longitudinal accelerations (u̇, ẇ, q̇)
/// from the full `derivative`. The lateral ones vanish by symmetry.
fn trim_residual(af: &Airframe, airspeed: f64, x: &Vector3<f64>) -> Vector3<f64> {
    let (s, act) = trim_condition(airspeed, x);
    let d = derivative(af, &s, &act, &Vector3::zeros());
    Vector3::new(d.v_body.x, d.v_body.z, d.w_body.y)
}

fn full_residual(af: &Airframe, s: &State, act: &Actuators) -> f64 {
    let d = derivative(af, s, act, &Vector3::zeros());
    d.v_body.amax().max(d.w_body.amax())
}

/// Why no trim was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrimError {
    /// Newton's Jacobian has no inverse (a degenerate airframe).
    #[error("trim at {airspeed_m_s} m/s: singular trim Jacobian")]
    SingularJacobian {
        /// The airspeed trimmed for (m/s).
        airspeed_m_s: f64,
    },
    /// Newton stopped with a residual left.
    #[error("trim at {airspeed_m_s} m/s did not converge (residual {residual:.3e})")]
    NoConvergence {
        /// The airspeed trimmed for (m/s).
        airspeed_m_s: f64,
        /// The largest acceleration residual left.
        residual: f64,
    },
    /// The trim needs more tilt or throttle than the actuators have.
    #[error(
        "trim at {airspeed_m_s} m/s needs λ = {lambda_rad:.3} rad, δ = {delta:.3}: outside the actuator range"
    )]
    OutOfRange {
        /// The airspeed trimmed for (m/s).
        airspeed_m_s: f64,
        /// The tilt found (rad).
        lambda_rad: f64,
        /// The throttle found.
        delta: f64,
    },
    /// Level flight below the stall speed has no trim.
    #[error(
        "level trim needs an airspeed above the stall speed {stall_m_s:.2} m/s, got {airspeed_m_s}"
    )]
    BelowStall {
        /// The airspeed asked for (m/s).
        airspeed_m_s: f64,
        /// The airframe's stall speed (m/s).
        stall_m_s: f64,
    },
    /// The level trim found needs pulling rotors, which the fixed-wing
    /// controller does not fly.
    #[error("level trim at {airspeed_m_s} m/s needs a pulling throttle {delta:.4}")]
    Pulling {
        /// The airspeed trimmed for (m/s).
        airspeed_m_s: f64,
        /// The throttle found.
        delta: f64,
    },
}

/// Newton iteration with a central-difference Jacobian and step halving.
fn solve_trim(af: &Airframe, airspeed: f64, guess: Vector3<f64>) -> Result<TrimPoint, TrimError> {
    let f = |x: &Vector3<f64>| trim_residual(af, airspeed, x);
    let mut x = guess;
    let mut r = f(&x);
    let mut iterations = 0;
    // Step for the Jacobian: balances truncation (h²) and round-off (ε/h).
    let h = 1e-6;
    while r.amax() > 1e-13 && iterations < 60 {
        iterations += 1;
        let mut jac = Matrix3::zeros();
        for k in 0..3 {
            let mut xp = x;
            let mut xm = x;
            xp[k] += h;
            xm[k] -= h;
            jac.set_column(k, &((f(&xp) - f(&xm)) / (2.0 * h)));
        }
        let step = jac.lu().solve(&(-r)).ok_or(TrimError::SingularJacobian {
            airspeed_m_s: airspeed,
        })?;
        let mut t = 1.0;
        loop {
            let xn = x + step * t;
            let rn = f(&xn);
            if rn.amax() < r.amax() || t < 1e-4 {
                x = xn;
                r = rn;
                break;
            }
            t *= 0.5;
        }
    }
    if r.amax().is_nan() || r.amax() >= 1e-10 {
        return Err(TrimError::NoConvergence {
            airspeed_m_s: airspeed,
            residual: r.amax(),
        });
    }
    let (state, actuators) = trim_condition(airspeed, &x);
    if actuators.lambda_r.abs() > af.tilt_limit_rad || actuators.delta_r.abs() > 1.0 {
        return Err(TrimError::OutOfRange {
            airspeed_m_s: airspeed,
            lambda_rad: x[1],
            delta: x[2],
        });
    }
    Ok(TrimPoint {
        airspeed_m_s: airspeed,
        pitch_rad: x[0],
        alpha_rad: if airspeed > 0.0 { x[0] } else { 0.0 },
        lambda_rad: x[1],
        delta: x[2],
        state,
        actuators,
        residual: full_residual(af, &state, &actuators),
        iterations,
    })
}

/// Nose-down hover, heading north (φ_v = 0), at rest: θ = −90°, λ = 0,
/// δ = −m g / 2 k_T (pulling).
pub fn hover_trim(af: &Airframe) -> Result<TrimPoint, TrimError> {
    let guess = Vector3::new(
        -std::f64::consts::FRAC_PI_2 + 0.01,
        0.01,
        -af.hover_throttle() * 0.9,
    );
    let mut t = solve_trim(af, 0.0, guess)?;
    t.alpha_rad = 0.0;
    Ok(t)
}

/// Wings-level flight north at `airspeed_m_s` (no wind, γ = 0): solves for
/// α (= θ), the collective tilt λ and the throttle δ > 0 (pushing) that zero
/// u̇, ẇ and q̇ of the full model.
pub fn level_trim(af: &Airframe, airspeed_m_s: f64) -> Result<TrimPoint, TrimError> {
    if !(airspeed_m_s.is_finite() && airspeed_m_s > af.stall_speed_m_s()) {
        return Err(TrimError::BelowStall {
            airspeed_m_s,
            stall_m_s: af.stall_speed_m_s(),
        });
    }
    // Small-angle guesses: lift = weight, thrust = drag, rotor moment = x_AC·L.
    let w = af.mass_kg * af.gravity_m_s2;
    let qs = 0.5 * af.air_density * airspeed_m_s * airspeed_m_s * af.wing_area_m2;
    let cl = w / qs;
    let alpha = (cl / af.cl_alpha_per_rad).min(af.alpha_stall_deg.to_radians() * 0.8);
    let drag = qs * (af.cd0 + af.k_induced * cl * cl);
    let delta = (drag / (2.0 * af.k_thrust_n)).max(0.01);
    let lambda = (-(af.x_ac_m * w) / (2.0 * af.rotor_x_m * af.k_thrust_n * delta)).clamp(-0.6, 0.6);
    let t = solve_trim(af, airspeed_m_s, Vector3::new(alpha, lambda, delta))?;
    if t.delta <= 0.0 {
        return Err(TrimError::Pulling {
            airspeed_m_s,
            delta: t.delta,
        });
    }
    Ok(t)
}

// ---------------------------------------------------------------------------
// The paper's SISO models

/// Hover models (paper eqs. 84-87): θ_v/u2, ψ_v/u1, p/u3, φ_v/u3, V_z/u4.
pub fn vtol_models(af: &Airframe) -> Result<Vec<TransferFunction>, TrimError> {
    let loops = [
        (Output::ThetaV, 2),
        (Output::PsiV, 1),
        (Output::RateP, 3),
        (Output::PhiV, 3),
        (Output::VzNed, 4),
    ];
    Ok(siso_models(af, &hover_trim(af)?, &loops))
}

/// Level-flight models (paper eqs. 88-91): θ/u2, ψ/u1, φ/u3, V/u4.
pub fn fixed_wing_models(
    af: &Airframe,
    airspeed_m_s: f64,
) -> Result<Vec<TransferFunction>, TrimError> {
    let loops = [
        (Output::Pitch, 2),
        (Output::Yaw, 1),
        (Output::Roll, 3),
        (Output::Airspeed, 4),
    ];
    Ok(siso_models(af, &level_trim(af, airspeed_m_s)?, &loops))
}

/// The model of each (output, virtual input u1..u4) about the trim `t`,
/// the other loops open.
fn siso_models(af: &Airframe, t: &TrimPoint, loops: &[(Output, usize)]) -> Vec<TransferFunction> {
    let lin = linearise(af, t);
    loops
        .iter()
        .map(|&(out, input)| lin.siso(af, out, input))
        .collect()
}

/// Both trim points and the SISO models, as text (`vskye-viz trim`).
pub fn trim_report(af: &Airframe, airspeed_m_s: f64) -> Result<String, TrimError> {
    use std::fmt::Write;
    let mut s = String::new();
    let hover = hover_trim(af)?;
    let level = level_trim(af, airspeed_m_s)?;
    let _ = writeln!(
        s,
        "Trim points (full non-linear model, Newton on dynamics::derivative)\n"
    );
    let _ = writeln!(s, "Hover (nose down, heading north, at rest):");
    let pitch_deg = hover.pitch_rad.to_degrees();
    let _ = writeln!(s, "  pitch θ          {pitch_deg:8.3} deg");
    actuator_lines(&mut s, &hover, af, "pulling");
    let _ = writeln!(s, "  residual         {:8.1e}\n", hover.residual);
    let (lift, drag) = level.lift_drag_n(af);
    let _ = writeln!(
        s,
        "Level flight at {airspeed_m_s} m/s (wings level, heading north, no wind):"
    );
    let alpha_deg = level.alpha_rad.to_degrees();
    let _ = writeln!(s, "  α = θ            {alpha_deg:8.3} deg");
    actuator_lines(&mut s, &level, af, "pushing");
    let _ = writeln!(
        s,
        "  lift, drag       {lift:8.3} N, {drag:.3} N (L/D {:.2})",
        lift / drag
    );
    let _ = writeln!(s, "  residual         {:8.1e}", level.residual);
    let _ = writeln!(s, "  stall speed      {:8.2} m/s\n", af.stall_speed_m_s());
    let _ = writeln!(
        s,
        "VTOL models about hover (paper eqs. 84-87; other loops open):"
    );
    for tf in vtol_models(af)? {
        let _ = writeln!(s, "  {:<10} {tf}", tf.name);
    }
    let _ = writeln!(
        s,
        "\nFixed-wing models about level flight at {airspeed_m_s} m/s (paper eqs. 88-91):"
    );
    for tf in fixed_wing_models(af, airspeed_m_s)? {
        let _ = writeln!(s, "  {:<10} {tf}", tf.name);
        let poles: Vec<String> = tf.poles.iter().map(|p| complex_string(*p)).collect();
        let zeros: Vec<String> = tf.zeros.iter().map(|p| complex_string(*p)).collect();
        let _ = writeln!(
            s,
            "  {:<10} poles [{}]  zeros [{}]",
            "",
            poles.join(", "),
            zeros.join(", ")
        );
    }
    Ok(s)
}

/// The lines a trim point's rotors share: the tilt, the throttle (its
/// thrust `sense`) and the thrust.
fn actuator_lines(s: &mut String, t: &TrimPoint, af: &Airframe, sense: &str) {
    use std::fmt::Write;
    let (lambda, lambda_deg) = (t.lambda_rad, t.lambda_rad.to_degrees());
    let _ = writeln!(
        s,
        "  tilt λ_R = λ_L   {lambda:8.4} rad ({lambda_deg:.3} deg)"
    );
    let _ = writeln!(s, "  throttle δ       {:8.4} ({sense})", t.delta);
    let _ = writeln!(s, "  thrust           {:8.3} N", t.thrust_n(af));
}

/// A complex number with 4 significant figures.
pub fn complex_string(z: Complex<f64>) -> String {
    if z.im == 0.0 {
        sig4(z.re)
    } else {
        format!(
            "{}{}{}j",
            sig4(z.re),
            if z.im < 0.0 { "-" } else { "+" },
            sig4(z.im.abs())
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::vtol::HoverEffectiveness;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn level_trim_at_15_m_s_reproduces_section_3() {
        let af = Airframe::default();
        let t = level_trim(&af, 15.0).unwrap();
        // vskye-model.md §3 prints α 2.67°, λ −0.150 rad, δ 0.0749, thrust
        // 1.47 N, L/D 5.1: each tolerance is half a unit of the last printed
        // digit (the doc's rounding).
        assert!(
            (t.alpha_rad.to_degrees() - 2.67).abs() <= 0.005,
            "{}",
            t.alpha_rad.to_degrees()
        );
        assert_eq!(t.pitch_rad, t.alpha_rad);
        assert!((t.lambda_rad + 0.150).abs() <= 0.0005, "{}", t.lambda_rad);
        assert!((t.delta - 0.0749).abs() <= 0.00005, "{}", t.delta);
        assert!((t.thrust_n(&af) - 1.47).abs() <= 0.005);
        let (lift, drag) = t.lift_drag_n(&af);
        assert!((lift / drag - 5.1).abs() <= 0.05, "{}", lift / drag);
        // Equilibrium of the full model, every component (lateral included).
        assert!(t.residual < 1e-9, "{}", t.residual);
        assert_eq!(t.actuators.delta_r, t.actuators.delta_l);
        assert_eq!(t.actuators.lambda_r, t.actuators.lambda_l);
        assert!((t.state.v_body.norm() - 15.0).abs() < 1e-12);
    }

    #[test]
    fn hover_trim_is_nose_down_at_the_hover_throttle() {
        let af = Airframe::default();
        let t = hover_trim(&af).unwrap();
        // Newton to round-off: exact values, 1e-9 tolerances.
        assert!((t.pitch_rad + std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert!(t.lambda_rad.abs() < 1e-9);
        assert!((t.delta + af.hover_throttle()).abs() < 1e-12);
        assert!(t.residual < 1e-9, "{}", t.residual);
        assert_eq!(t.airspeed_m_s, 0.0);
    }

    #[test]
    fn trims_fail_cleanly_outside_the_envelope() {
        let af = Airframe::default();
        assert!(
            level_trim(&af, 9.0).is_err(),
            "below the 9.48 m/s stall speed"
        );
        // Far aft aerodynamic centre: the tilt range cannot balance it.
        let aft = Airframe {
            x_ac_m: 0.2,
            ..Airframe::default()
        };
        assert!(level_trim(&aft, 15.0).is_err());
    }

    #[test]
    fn hover_models_match_the_section_3_effectiveness() {
        let af = Airframe::default();
        let m = vtol_models(&af).unwrap();
        let e = HoverEffectiveness::of(&af);
        let (theta, psi, p, phi, vz) = (&m[0], &m[1], &m[2], &m[3], &m[4]);
        // Exact double integrators (the hover has no aerodynamic stiffness)
        // and, for V_z, a first-order integrator (the erratum of eq. 87).
        for (tf, order) in [(theta, 2), (psi, 2), (p, 1), (phi, 2), (vz, 1)] {
            assert_eq!(tf.num.len(), 1, "{tf}");
            assert_eq!(tf.order(), order, "{tf}");
            assert_eq!(tf.integrators(), order, "{tf}");
        }
        // §3 prints −61.3, 137.5, 26.2: half a unit of the last digit. For
        // u3 it prints 38.5, but the closed form is 38.449 (0.35·9.8·0.3746
        // / 0.033418), which that figure rounds up via 38.45: half a unit of
        // 38.45's last digit.
        assert!((theta.gain() + 61.3).abs() <= 0.05, "{theta}");
        assert!((psi.gain() - 137.5).abs() <= 0.05, "{psi}");
        assert!((p.gain() - 38.45).abs() <= 0.005, "{p}");
        assert!((phi.gain() - 38.45).abs() <= 0.005, "{phi}");
        assert!((vz.gain() - 26.2).abs() <= 0.05, "{vz}");
        // And the closed forms of vtol.rs, which leave out I_xz: its cross
        // terms are ~I_xz/I_zz ≈ 1e-4 of the other axis's moment, far above
        // the finite differences' 1e-10, so 1e-4 relative.
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(theta.gain(), e.q_dot_u2) < 1e-4);
        assert!(rel(psi.gain(), e.r_dot_u1) < 1e-4);
        assert!(rel(p.gain(), e.p_dot_u3) < 1e-4);
        assert!(rel(vz.gain(), e.z_ddot_u4) < 1e-4);
        assert_eq!(format!("{theta}"), "G_theta_v(s) = (-61.27) / (s^2)");
        assert_eq!(format!("{vz}"), "G_V_z(s) = (26.19) / (s)");
    }

    #[test]
    fn level_flight_models_have_the_rotor_effectiveness_as_high_frequency_gain() {
        let af = Airframe::default();
        let t = level_trim(&af, 15.0).unwrap();
        let m = fixed_wing_models(&af, 15.0).unwrap();
        let (theta, psi, phi, v) = (&m[0], &m[1], &m[2], &m[3]);
        // Closed forms at the trim (λ, δ, α = θ): per unit u, the rotor
        // moments are M_y/u2 = x_m k_T δ cos λ; M/u1 = 2(y_m k_T sin λ −
        // k_τ cos λ, 0, y_m k_T cos λ + k_τ sin λ); M/u3 = (−y_m k_T δ cos λ
        // − k_τ δ sin λ, 0, y_m k_T δ sin λ − k_τ δ cos λ), taken through
        // J⁻¹ and the 3-2-1 kinematics at θ: ψ̈ = ṙ/cos θ, φ̈ = ṗ + tan θ ṙ;
        // and V̇/u4 = 2 k_T cos(α + λ)/m.
        let (l, d, th) = (t.lambda_rad, t.delta, t.pitch_rad);
        let j_inv = crate::dynamics::inertia(&af).try_inverse().unwrap();
        let (kt, kq, xm, ym) = (af.k_thrust_n, af.k_torque_nm, af.rotor_x_m, af.rotor_y_m);
        let m_u1 = Vector3::new(
            2.0 * (ym * kt * l.sin() - kq * l.cos()),
            0.0,
            2.0 * (ym * kt * l.cos() + kq * l.sin()),
        );
        let m_u3 = Vector3::new(
            -ym * kt * d * l.cos() - kq * d * l.sin(),
            0.0,
            ym * kt * d * l.sin() - kq * d * l.cos(),
        );
        let w_u1 = j_inv * m_u1;
        let w_u3 = j_inv * m_u3;
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        // Finite differences ~1e-9 relative: 1e-6 is generous.
        assert!(
            rel(theta.gain(), xm * kt * d * l.cos() / af.iyy) < 1e-6,
            "{theta}"
        );
        assert!(rel(psi.gain(), w_u1.z / th.cos()) < 1e-6, "{psi}");
        assert!(rel(phi.gain(), w_u3.x + th.tan() * w_u3.z) < 1e-6, "{phi}");
        assert!(
            rel(v.gain(), 2.0 * kt * (t.alpha_rad + l).cos() / af.mass_kg) < 1e-6,
            "{v}"
        );
        // vskye-model.md §4: φ̈/u3 ≈ −7.6 (its rounding, ±0.05).
        assert!((phi.gain() + 7.6).abs() < 0.05);
        // Structure: θ/u2 and V/u4 share the longitudinal poles (u, w, q, θ:
        // 4th order), ψ/u1 has the heading integrator on top of the
        // lateral ones, and the short period is stable and well damped.
        // (Different Krylov bases: equal to round-off, 1e-9 relative.)
        assert_eq!(theta.den.len(), v.den.len());
        assert!(theta
            .den
            .iter()
            .zip(&v.den)
            .all(|(a, b)| (a - b).abs() <= 1e-9 * a.abs().max(1.0)));
        assert_eq!(theta.order(), 4);
        assert_eq!(psi.order(), phi.order() + 1);
        let sp: Vec<_> = theta.poles.iter().filter(|p| p.im.abs() > 1.0).collect();
        assert_eq!(sp.len(), 2);
        assert!(
            sp.iter().all(|p| p.re < 0.0 && -p.re / p.norm() > 0.5),
            "{sp:?}"
        );
    }

    /// C (sI − A)⁻¹ b by a complex linear solve.
    fn direct(
        a: &SMatrix<f64, NX, NX>,
        b: &SVector<f64, NX>,
        c: &SMatrix<f64, 1, NX>,
        s: Complex<f64>,
    ) -> Complex<f64> {
        let m = DMatrix::from_fn(
            NX,
            NX,
            |i, j| if i == j { s } else { Complex::new(0.0, 0.0) } - Complex::new(a[(i, j)], 0.0),
        );
        let rhs = DVector::from_fn(NX, |i, _| Complex::new(b[i], 0.0));
        let x = m.lu().solve(&rhs).unwrap();
        (0..NX).map(|i| x[i] * c[i]).sum()
    }

    #[test]
    fn reduced_transfer_functions_equal_the_state_space_response() {
        let af = Airframe::default();
        let hover = linearise(&af, &hover_trim(&af).unwrap());
        let level = linearise(&af, &level_trim(&af, 15.0).unwrap());
        let cases = [
            (&hover, Output::ThetaV, 2),
            (&hover, Output::PsiV, 1),
            (&hover, Output::RateP, 3),
            (&hover, Output::VzNed, 4),
            (&level, Output::Pitch, 2),
            (&level, Output::Yaw, 1),
            (&level, Output::Roll, 3),
            (&level, Output::Airspeed, 4),
            (&level, Output::Sideslip, 1),
            (&level, Output::Altitude, 2),
        ];
        for (lin, y, k) in cases {
            let tf = lin.siso(&af, y, k);
            let b = lin.b.column(k - 1).into_owned();
            let c = lin.output_row(&af, y);
            for s in [
                Complex::new(0.7, 2.3),
                Complex::new(-0.3, 9.0),
                Complex::new(4.0, 0.5),
            ] {
                let g = direct(&lin.a, &b, &c, s);
                // A cancelled pair within 1e-4 (CANCEL_TOL) changes G by
                // about that fraction away from it: 1e-3 relative.
                assert!(
                    (tf.eval(s) - g).norm() <= 1e-3 * g.norm(),
                    "{tf}: {} vs {g} at {s}",
                    tf.eval(s)
                );
            }
        }
    }

    #[test]
    fn numbers_and_polynomials_print_readably() {
        assert_eq!(sig4(-61.2744), "-61.27");
        assert_eq!(sig4(137.5), "137.5");
        assert_eq!(sig4(163.04), "163");
        assert_eq!(sig4(0.5548), "0.5548");
        assert_eq!(sig4(2.236e7), "2.236e7");
        assert_eq!(
            poly_string(&[1.0, 13.84, 77.31, 13.36, -0.5548]),
            "s^4 + 13.84 s^3 + 77.31 s^2 + 13.36 s - 0.5548"
        );
        assert_eq!(poly_string(&[1.0, 0.0, 0.0]), "s^2");
        assert_eq!(poly_string(&[-7.6, 0.0, -1.772]), "-7.6 s^2 - 1.772");
        assert_eq!(poly_string(&[0.0]), "0");
    }

    #[test]
    fn the_report_prints_both_trims_and_all_models() {
        let r = trim_report(&Airframe::default(), 15.0).unwrap();
        for needle in [
            "2.674 deg",
            "-0.1502 rad",
            "0.0749 (pushing)",
            "-0.3746 (pulling)",
            "L/D 5.13",
            "G_theta_v(s) = (-61.27) / (s^2)",
            "G_V(s) = (26.05 s^3",
        ] {
            assert!(r.contains(needle), "missing {needle:?} in\n{r}");
        }
        assert_eq!(r.matches("G_").count(), 9);
    }
}
