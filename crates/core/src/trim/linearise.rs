//! Linearisation of the full model about a trim point by central
//! differences, and the outputs it is seen through.

use super::*;

/// `ẋ = A x + B u` about a trim. State order: δp_NED (0..3), δv_body (3..6),
/// δe (6..9, body-axis rotation vector, q = q_trim ⊗ exp(δe)), δω (9..12).
/// Inputs: δu1..δu4 (mixer virtual inputs).
#[derive(Debug, Clone, PartialEq)]
pub struct Linearisation {
    /// The trim point linearised about.
    pub trim: TrimPoint,
    /// State matrix ∂ẋ/∂x (SI units, rad).
    pub a: SMatrix<f64, NX, NX>,
    /// Input matrix ∂ẋ/∂u (per unit virtual input).
    pub b: SMatrix<f64, NX, NU>,
}

/// Outputs the SISO models can be taken on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// Vertical Euler θ_v (rad).
    ThetaV,
    /// Vertical Euler ψ_v (rad).
    PsiV,
    /// Vertical Euler φ_v (rad), the hover heading.
    PhiV,
    /// Body roll rate p (rad/s).
    RateP,
    /// NED vertical speed (m/s, down +).
    VzNed,
    /// 3-2-1 roll φ (rad).
    Roll,
    /// 3-2-1 pitch θ (rad).
    Pitch,
    /// 3-2-1 yaw ψ (rad).
    Yaw,
    /// Airspeed (m/s), no wind.
    Airspeed,
    /// Sideslip β (rad).
    Sideslip,
    /// Altitude −z (m).
    Altitude,
    /// Ground-track course atan2(v_E, v_N) (rad).
    Course,
}

impl Output {
    /// Short name used in printouts (`G_<name>`).
    pub fn name(self) -> &'static str {
        match self {
            Output::ThetaV => "theta_v",
            Output::PsiV => "psi_v",
            Output::PhiV => "phi_v",
            Output::RateP => "p",
            Output::VzNed => "V_z",
            Output::Roll => "phi",
            Output::Pitch => "theta",
            Output::Yaw => "psi",
            Output::Airspeed => "V",
            Output::Sideslip => "beta",
            Output::Altitude => "h",
            Output::Course => "chi",
        }
    }

    pub(super) fn is_angle(self) -> bool {
        matches!(
            self,
            Output::ThetaV
                | Output::PsiV
                | Output::PhiV
                | Output::Roll
                | Output::Pitch
                | Output::Yaw
                | Output::Course
        )
    }

    /// Value of the output at state `s` (no wind).
    pub fn value(self, af: &Airframe, s: &State) -> f64 {
        let q = s.attitude();
        match self {
            Output::ThetaV => vertical_from_quat(&q).theta_v,
            Output::PsiV => vertical_from_quat(&q).psi_v,
            Output::PhiV => vertical_from_quat(&q).phi_v,
            Output::RateP => s.w_body.x,
            Output::VzNed => s.v_ned().z,
            Output::Roll => euler_from_quat(&q).roll,
            Output::Pitch => euler_from_quat(&q).pitch,
            Output::Yaw => euler_from_quat(&q).yaw,
            Output::Airspeed => s.v_body.norm(),
            Output::Sideslip => aero_loads(af, &s.v_body, &q, &Vector3::zeros()).beta,
            Output::Altitude => -s.p_ned.z,
            Output::Course => {
                let v = s.v_ned();
                v.y.atan2(v.x)
            }
        }
    }
}

/// Right-Jacobian inverse of SO(3): ė = J_r⁻¹(e) ω for q = q₀ ⊗ exp(e).
pub(super) fn jr_inv(e: &Vector3<f64>) -> Matrix3<f64> {
    let th = e.norm();
    let k = e.cross_matrix();
    if th < 1e-6 {
        return Matrix3::identity() + 0.5 * k + k * k / 12.0;
    }
    let c = 1.0 / (th * th) - (1.0 + th.cos()) / (2.0 * th * th.sin());
    Matrix3::identity() + 0.5 * k + c * k * k
}

/// Applies a 12-state perturbation to a trim state.
pub fn perturb(x0: &State, dx: &SVector<f64, NX>) -> State {
    let q0 = x0.attitude();
    let e = Vector3::new(dx[6], dx[7], dx[8]);
    let q = q0 * UnitQuaternion::from_scaled_axis(e);
    State {
        p_ned: x0.p_ned + Vector3::new(dx[0], dx[1], dx[2]),
        v_body: x0.v_body + Vector3::new(dx[3], dx[4], dx[5]),
        q: q.into_inner(),
        w_body: x0.w_body + Vector3::new(dx[9], dx[10], dx[11]),
    }
}

/// Step of the central differences: truncation error ~h², round-off ~ε/h;
/// 1e-5 keeps both near 1e-10 relative for the model's O(1..100) slopes.
pub(super) const FD_STEP: f64 = 1e-5;

/// Linearises the full model about `trim` by central differences.
pub fn linearise(af: &Airframe, trim: &TrimPoint) -> Linearisation {
    let u0 = trim.virtual_inputs();
    let f = |dx: &SVector<f64, NX>, du: &SVector<f64, NU>| -> SVector<f64, NX> {
        let s = perturb(&trim.state, dx);
        let u = Virtual {
            u1: u0.u1 + du[0],
            u2: u0.u2 + du[1],
            u3: u0.u3 + du[2],
            u4: u0.u4 + du[3],
        };
        let d = derivative(af, &s, &mix(&u), &Vector3::zeros());
        let e = Vector3::new(dx[6], dx[7], dx[8]);
        let e_dot = jr_inv(&e) * s.w_body;
        let mut out = SVector::<f64, NX>::zeros();
        out.fixed_rows_mut::<3>(0).copy_from(&d.p_ned);
        out.fixed_rows_mut::<3>(3).copy_from(&d.v_body);
        out.fixed_rows_mut::<3>(6).copy_from(&e_dot);
        out.fixed_rows_mut::<3>(9).copy_from(&d.w_body);
        out
    };
    let zx = SVector::<f64, NX>::zeros();
    let zu = SVector::<f64, NU>::zeros();
    let mut a = SMatrix::<f64, NX, NX>::zeros();
    for k in 0..NX {
        let mut dp = zx;
        dp[k] = FD_STEP;
        a.set_column(k, &((f(&dp, &zu) - f(&(-dp), &zu)) / (2.0 * FD_STEP)));
    }
    let mut b = SMatrix::<f64, NX, NU>::zeros();
    for k in 0..NU {
        let mut dp = zu;
        dp[k] = FD_STEP;
        b.set_column(k, &((f(&zx, &dp) - f(&zx, &(-dp))) / (2.0 * FD_STEP)));
    }
    Linearisation { trim: *trim, a, b }
}

impl Linearisation {
    /// Output row C (1 × 12) of `y` about the trim, by central differences.
    pub fn output_row(&self, af: &Airframe, y: Output) -> SMatrix<f64, 1, NX> {
        let mut c = SMatrix::<f64, 1, NX>::zeros();
        for k in 0..NX {
            let mut dp = SVector::<f64, NX>::zeros();
            dp[k] = FD_STEP;
            let yp = y.value(af, &perturb(&self.trim.state, &dp));
            let ym = y.value(af, &perturb(&self.trim.state, &(-dp)));
            let dy = if y.is_angle() {
                wrap_pi(yp - ym)
            } else {
                yp - ym
            };
            c[k] = dy / (2.0 * FD_STEP);
        }
        c
    }

    /// `y(s)/u_k(s)` for virtual input `input` ∈ 1..=4, the others held.
    pub fn siso(&self, af: &Airframe, y: Output, input: usize) -> TransferFunction {
        assert!((1..=NU).contains(&input), "virtual inputs are u1..u4");
        let b = self.b.column(input - 1).into_owned();
        let name = format!("{}/u{input}", y.name());
        TransferFunction::from_state_space(&name, y.name(), &self.a, &b, &self.output_row(af, y))
    }

    /// `y(s)/v(s)` for an input entering through an arbitrary column
    /// `b_col` (e.g. a decoupled combination of the virtual inputs).
    pub fn siso_with_input(
        &self,
        af: &Airframe,
        y: Output,
        b_col: &SVector<f64, NX>,
        label: &str,
    ) -> TransferFunction {
        let name = format!("{}/{label}", y.name());
        TransferFunction::from_state_space(&name, y.name(), &self.a, b_col, &self.output_row(af, y))
    }
}
