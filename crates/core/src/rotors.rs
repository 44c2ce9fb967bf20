//! The two tilting rotors: thrust, reaction torque, and actuator dynamics.
//!
//! Rotor i is the body frame turned about Y_B by its tilt λ_i; its axis in
//! body axes is `a_i = (cos λ_i, 0, -sin λ_i)`. Throttle δ_i ∈ [-1, 1] is
//! signed: δ < 0 spins the rotor in reverse and pulls toward the tail (the
//! hover sense), δ > 0 pushes toward the nose (fixed-wing sense).

use crate::params::Airframe;
use nalgebra::Vector3;

/// Actuator positions: the four flight controls.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Actuators {
    /// Right rotor throttle δ_R ∈ [-1, 1].
    pub delta_r: f64,
    /// Left rotor throttle δ_L ∈ [-1, 1].
    pub delta_l: f64,
    /// Right rotor tilt λ_R (rad).
    pub lambda_r: f64,
    /// Left rotor tilt λ_L (rad).
    pub lambda_l: f64,
}

impl Actuators {
    /// Nose-down hover: both rotors untilted at the throttle that balances
    /// the weight (negative δ: the rotors pull along −X_B, up).
    pub fn hover(af: &Airframe) -> Self {
        let h = af.hover_throttle();
        Self {
            delta_r: -h,
            delta_l: -h,
            lambda_r: 0.0,
            lambda_l: 0.0,
        }
    }

    /// Clamps to the physical ranges: |δ| ≤ 1, |λ| ≤ the servo limit.
    pub(crate) fn clamped(&self, af: &Airframe) -> Self {
        let l = af.tilt_limit_rad;
        Self {
            delta_r: self.delta_r.clamp(-1.0, 1.0),
            delta_l: self.delta_l.clamp(-1.0, 1.0),
            lambda_r: self.lambda_r.clamp(-l, l),
            lambda_l: self.lambda_l.clamp(-l, l),
        }
    }

    /// No position is NaN or infinite (a controller's blow-up check).
    pub fn is_finite(&self) -> bool {
        self.delta_r.is_finite()
            && self.delta_l.is_finite()
            && self.lambda_r.is_finite()
            && self.lambda_l.is_finite()
    }
}

/// Rotor axis in body axes for tilt `lambda` (rad).
pub fn rotor_axis_body(lambda: f64) -> Vector3<f64> {
    Vector3::new(lambda.cos(), 0.0, -lambda.sin())
}

/// Hub positions relative to the CG, body axes: (right, left). A lateral
/// CG offset `cg_y_m` shifts both arms by −cg_y_m (subtracting +0 is exact,
/// so the nominal airframe keeps its bits).
pub fn rotor_positions_body(af: &Airframe) -> (Vector3<f64>, Vector3<f64>) {
    (
        Vector3::new(-af.rotor_x_m, af.rotor_y_m - af.cg_y_m, 0.0),
        Vector3::new(-af.rotor_x_m, -af.rotor_y_m - af.cg_y_m, 0.0),
    )
}

/// A rotor's true tilt (rad): the actuated λ plus the servo zero error.
/// The offset is added only when set, so that a nominal airframe's tilt
/// keeps its bits (λ + 0 would turn −0 into +0).
pub fn true_tilt(lambda: f64, offset_deg: f64) -> f64 {
    if offset_deg == 0.0 {
        lambda
    } else {
        lambda + offset_deg.to_radians()
    }
}

/// Total rotor force and moment about the CG in body axes: thrust, thrust
/// moments and the counter-rotating reaction torques
/// (`τ_R = +s_R k_τ δ_R a_R`, `τ_L = -s_L k_τ δ_L a_L`, with the build
/// factors `s = thrust_scale` and each axis `a` at the true tilt).
pub(crate) fn rotor_loads(af: &Airframe, act: &Actuators) -> (Vector3<f64>, Vector3<f64>) {
    let r = RotorLoads::new(af, act);
    (r.force_body, r.moment_body)
}

/// Everything the rotors do at one actuator position (body axes).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct RotorLoads {
    /// Thrust vectors (N): right, left.
    pub thrust_r_body: Vector3<f64>,
    /// Left rotor's thrust vector (N).
    pub thrust_l_body: Vector3<f64>,
    /// Signed thrust along each rotor axis (N, `k_T δ`, < 0 toward the tail): right, left.
    pub thrust_axial_n: [f64; 2],
    /// Total force (N) and moment about the CG (N·m), as `rotor_loads`.
    pub force_body: Vector3<f64>,
    /// Total moment about the CG (N·m): thrust moments and reaction torques.
    pub moment_body: Vector3<f64>,
}

impl RotorLoads {
    /// The rotors' loads with the actuators at `act` (inlined: the
    /// allocator evaluates it many times per control step).
    #[inline]
    pub fn new(af: &Airframe, act: &Actuators) -> Self {
        let [off_r, off_l] = af.tilt_offset_deg;
        let (a_r, a_l) = (
            rotor_axis_body(true_tilt(act.lambda_r, off_r)),
            rotor_axis_body(true_tilt(act.lambda_l, off_l)),
        );
        // Per-rotor build factors fold into the constants (× 1.0 is exact).
        let [s_r, s_l] = af.thrust_scale;
        let (kt_r, kt_l) = (af.k_thrust_n * s_r, af.k_thrust_n * s_l);
        let (kq_r, kq_l) = (af.k_torque_nm * s_r, af.k_torque_nm * s_l);
        let (t_r, t_l) = (kt_r * act.delta_r * a_r, kt_l * act.delta_l * a_l);
        let (r_r, r_l) = rotor_positions_body(af);
        let tau_r = kq_r * act.delta_r * a_r;
        let tau_l = -kq_l * act.delta_l * a_l;
        Self {
            thrust_r_body: t_r,
            thrust_l_body: t_l,
            thrust_axial_n: [kt_r * act.delta_r, kt_l * act.delta_l],
            force_body: t_r + t_l,
            moment_body: r_r.cross(&t_r) + r_l.cross(&t_l) + tau_r + tau_l,
        }
    }
}

/// Servo and motor dynamics between the commanded and the actual actuator
/// positions. Ideal (actual = command) unless the airframe sets a lag, a
/// servo rate limit or a thrust-reversal time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ActuatorDynamics {
    /// Actual positions now.
    pub actual: Actuators,
    /// Remaining reversal dead time per rotor (s): (right, left).
    reversing_s: [f64; 2],
    /// Sense of rotation the motor is spun up in: -1, 0 or +1.
    sense: [f64; 2],
}

impl ActuatorDynamics {
    /// Actuators at rest at `initial`, each motor spun up in its sense.
    pub fn new(initial: Actuators) -> Self {
        Self {
            actual: initial,
            reversing_s: [0.0; 2],
            sense: [sign0(initial.delta_r), sign0(initial.delta_l)],
        }
    }

    /// Advances the actuators by `dt` toward `cmd` (already clamped).
    pub fn step(&mut self, af: &Airframe, cmd: &Actuators, dt: f64) {
        if af.ideal_actuators() {
            self.actual = *cmd;
            return;
        }
        let lam = |cur: f64, target: f64| {
            let mut next = lag(cur, target, af.servo_tau_s, dt);
            if af.servo_rate_rad_s > 0.0 {
                let max = af.servo_rate_rad_s * dt;
                next = cur + (next - cur).clamp(-max, max);
            }
            next
        };
        self.actual.lambda_r = lam(self.actual.lambda_r, cmd.lambda_r);
        self.actual.lambda_l = lam(self.actual.lambda_l, cmd.lambda_l);
        let cmds = [cmd.delta_r, cmd.delta_l];
        let mut out = [self.actual.delta_r, self.actual.delta_l];
        for i in 0..2 {
            out[i] = self.motor(af, i, out[i], cmds[i], dt);
        }
        self.actual.delta_r = out[0];
        self.actual.delta_l = out[1];
    }

    fn motor(&mut self, af: &Airframe, i: usize, cur: f64, cmd: f64, dt: f64) -> f64 {
        if af.reversal_time_s <= 0.0 {
            return lag(cur, cmd, af.motor_tau_s, dt);
        }
        let want = sign0(cmd);
        if self.reversing_s[i] <= 0.0
            && want != 0.0
            && self.sense[i] != 0.0
            && want != self.sense[i]
        {
            // The rotor has to stop and spin up the other way: no thrust meanwhile.
            self.reversing_s[i] = af.reversal_time_s;
            self.sense[i] = want;
        }
        if self.reversing_s[i] > 0.5 * dt {
            self.reversing_s[i] -= dt;
            return 0.0;
        }
        self.reversing_s[i] = 0.0;
        if want != 0.0 {
            self.sense[i] = want;
        }
        lag(cur, cmd, af.motor_tau_s, dt)
    }
}

fn sign0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Exact discretisation of a first-order lag with time constant `tau`.
fn lag(cur: f64, target: f64, tau: f64, dt: f64) -> f64 {
    if tau <= 0.0 {
        target
    } else {
        target + (cur - target) * (-dt / tau).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counter_rotating_torques_cancel() {
        let af = Airframe::default();
        for &d in &[-1.0, -0.3746, 0.2, 1.0] {
            for &l in &[-0.5, 0.0, 0.3] {
                let act = Actuators {
                    delta_r: d,
                    delta_l: d,
                    lambda_r: l,
                    lambda_l: l,
                };
                let tau_r = af.k_torque_nm * act.delta_r * rotor_axis_body(act.lambda_r);
                let tau_l = -af.k_torque_nm * act.delta_l * rotor_axis_body(act.lambda_l);
                assert!((tau_r + tau_l).norm() < 1e-15);
                // Symmetric thrust and equal tilt: no roll or yaw moment at all.
                let (_, m) = rotor_loads(&af, &act);
                assert!(m.x.abs() < 1e-15 && m.z.abs() < 1e-15, "{m:?}");
            }
        }
    }

    #[test]
    fn reversal_gap_gives_no_thrust_for_the_set_time() {
        let af = Airframe {
            reversal_time_s: 0.3,
            ..Airframe::default()
        };
        let mut dynamics = ActuatorDynamics::new(Actuators {
            delta_r: -0.4,
            delta_l: -0.4,
            ..Default::default()
        });
        let cmd = Actuators {
            delta_r: 0.2,
            delta_l: 0.2,
            ..Default::default()
        };
        let dt = 0.001;
        let mut zero_steps = 0;
        for _ in 0..600 {
            dynamics.step(&af, &cmd, dt);
            if dynamics.actual.delta_r == 0.0 {
                zero_steps += 1;
            }
        }
        assert_eq!(zero_steps, 300);
        assert_eq!(dynamics.actual.delta_r, 0.2);
    }

    #[test]
    fn first_order_lag_reaches_63_percent_at_tau() {
        let af = Airframe {
            servo_tau_s: 0.05,
            ..Airframe::default()
        };
        let mut dynamics = ActuatorDynamics::new(Actuators::default());
        let cmd = Actuators {
            lambda_r: 0.1,
            ..Default::default()
        };
        for _ in 0..50 {
            dynamics.step(&af, &cmd, 0.001);
        }
        let expect = 0.1 * (1.0 - (-1.0f64).exp());
        assert!((dynamics.actual.lambda_r - expect).abs() < 1e-12);
    }
}
