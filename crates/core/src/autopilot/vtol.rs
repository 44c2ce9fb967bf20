//! The VTOL cascade (paper §4.1, vskye-model.md §4).
//!
//! Inner loops on the vertical Euler angles and rates: heading rate p →
//! differential tilt u3, θ_v → collective tilt u2, ψ_v → differential
//! throttle u1, vertical speed → collective throttle u4. Outer loops: x →
//! θ_v reference, y → ψ_v reference (both in the heading frame, so they keep
//! working when the heading is not north), altitude → vertical-speed
//! reference, and, in the tuned set, heading φ_v → p reference.

use crate::autopilot::wind_laws::{weathervane_rate, WindHover, WindParams};
use crate::autopilot::{ControlLog, ControlStep, Controller, Refs};
pub use crate::control::design::{
    pi_for_integrator, pid_for_double_integrator, pid_for_lagged_double_integrator,
};
use crate::control::{Estimate, Pid, PidGains, Virtual};
use crate::frames::wrap_pi;
use crate::params::Airframe;
use crate::problem::{join, Problems, Validate};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Gains of every VTOL loop. Angles in rad, speeds in m/s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VtolGains {
    /// θ_v → u2.
    pub theta_v: PidGains,
    /// Body rate p → u3.
    pub rate_p: PidGains,
    /// ψ_v → u1.
    pub psi_v: PidGains,
    /// Vertical speed (NED, down +) → u4, offset = −hover throttle.
    pub vz: PidGains,
    /// x (heading frame) → θ_v reference.
    pub x: PidGains,
    /// y (heading frame) → ψ_v reference.
    pub y: PidGains,
    /// z (NED) → vertical-speed reference.
    pub z: PidGains,
    /// Heading φ_v → p reference; absent in the published set, which only
    /// damps the heading rate.
    #[serde(default)]
    pub heading: Option<PidGains>,
}

/// Hover control effectiveness (per unit virtual input) of an airframe,
/// from the model's linearisation about nose-down hover.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoverEffectiveness {
    /// ṙ per u1 (rad/s²), drives ψ_v.
    pub r_dot_u1: f64,
    /// q̇ per u2 (rad/s²), drives θ_v.
    pub q_dot_u2: f64,
    /// ṗ per u3 (rad/s²), drives the heading rate.
    pub p_dot_u3: f64,
    /// z̈ per u4 (m/s²).
    pub z_ddot_u4: f64,
}

impl HoverEffectiveness {
    /// The effectiveness of airframe `af` in hover.
    pub fn of(af: &Airframe) -> Self {
        let d = af.hover_throttle();
        Self {
            r_dot_u1: 2.0 * af.rotor_y_m * af.k_thrust_n / af.izz,
            q_dot_u2: -af.rotor_x_m * af.k_thrust_n * d / af.iyy,
            p_dot_u3: af.rotor_y_m * af.k_thrust_n * d / af.ixx,
            z_ddot_u4: 2.0 * af.k_thrust_n / af.mass_kg,
        }
    }
}

impl VtolGains {
    /// The authors' gains with signs mapped to this model's frames
    /// (vskye-model.md §4 table). Known to limit-cycle in θ_v.
    pub fn published(af: &Airframe) -> Self {
        let deg10 = 10f64.to_radians();
        Self {
            theta_v: PidGains::new(-0.549, 0.450, 0.111, -0.6, 0.6),
            rate_p: PidGains::new(0.2421, 6.3879, 0.0264, -0.8, 0.8),
            psi_v: PidGains::new(0.8757, 0.4816, 0.1199, -0.3, 0.3),
            vz: PidGains::new(0.42, 11.3514, 0.0471, -0.8, 0.0).with_offset(-af.hover_throttle()),
            x: PidGains::new(-0.5363, 17.0146, 0.8299, -deg10, deg10),
            y: PidGains::new(-0.5691, 16.6404, 0.9487, -deg10, deg10),
            z: PidGains::new(0.9270, 10.0761, 0.4708, -4.0, 4.0),
            heading: None,
        }
    }

    /// This project's default, designed by pole placement on the linearised
    /// hover model of `af` (so it follows airframe overrides):
    ///
    /// - θ_v and ψ_v (double integrators): PID, ω 8 rad/s, ζ 0.7, third pole
    ///   at −3 rad/s, placed exactly behind the servo (θ_v) and motor (ψ_v)
    ///   lags of `af` ([`pid_for_lagged_double_integrator`]; ideal
    ///   actuators: the closed forms);
    /// - heading rate p and vertical speed (integrators): PI, ω 10 and
    ///   5 rad/s, ζ 0.8 and 0.9;
    /// - x, y (ẍ = ∓g·angle): PD, ω 2.2 rad/s, ζ 0.8, derivative on the
    ///   measured velocity so setpoint steps give no kick, plus a slow
    ///   integral (Ti 6 s) active within 0.25 m of the reference, or beyond
    ///   once stopped short (< 0.05 m/s), which trims out the lean a wind
    ///   needs without overshooting the steps;
    /// - altitude: P, 1.2 /s, into a ±4 m/s vertical-speed reference;
    /// - heading: P, 2 /s, into a ±1 rad/s rate reference.
    ///
    /// Rerun the design with `vskye-viz tune`.
    pub fn tuned(af: &Airframe) -> Self {
        let e = HoverEffectiveness::of(af);
        let g = af.gravity_m_s2;
        let deg10 = 10f64.to_radians();
        // θ_v tilts the rotors (servo lag), ψ_v splits the thrust (motor lag).
        let (kc, ti, td) =
            pid_for_lagged_double_integrator(e.q_dot_u2, af.servo_tau_s, 8.0, 0.7, 3.0);
        let theta_v = PidGains::new(kc, ti, td, -0.6, 0.6);
        let (kc, ti, td) =
            pid_for_lagged_double_integrator(e.r_dot_u1, af.motor_tau_s, 8.0, 0.7, 3.0);
        let psi_v = PidGains::new(kc, ti, td, -0.3, 0.3);
        let (kc, ti) = pi_for_integrator(e.p_dot_u3, 10.0, 0.8);
        let rate_p = PidGains::new(kc, ti, 0.0, -0.8, 0.8);
        let (kc, ti) = pi_for_integrator(e.z_ddot_u4, 5.0, 0.9);
        let vz = PidGains::new(kc, ti, 0.0, -0.8, 0.0).with_offset(-af.hover_throttle());
        // ẍ_h = −g θ_v and ÿ_h = −g ψ_v: PD with s² + 2ζω s + ω².
        let (w, z) = (XY_OMEGA, XY_ZETA);
        let kp = -w * w / g;
        let td_xy = 2.0 * z / w;
        Self {
            theta_v,
            rate_p,
            psi_v,
            vz,
            x: PidGains::new(kp, XY_TI, td_xy, -deg10, deg10)
                .d_on_measurement()
                .with_integral_zone(XY_ZONE)
                .with_integration_at_rest(XY_AT_REST_M_S),
            y: PidGains::new(kp, XY_TI, td_xy, -deg10, deg10)
                .d_on_measurement()
                .with_integral_zone(XY_ZONE)
                .with_integration_at_rest(XY_AT_REST_M_S),
            z: PidGains::new(ALT_KP, 0.0, 0.0, -4.0, 4.0),
            heading: Some(PidGains::new(2.0, 0.0, 0.0, -1.0, 1.0)),
        }
    }
}

impl Validate for VtolGains {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; table[theta_v, rate_p, psi_v, vz, x, y, z]);
        if let Some(h) = &self.heading {
            out.table(&join(path, "heading"), h);
        }
    }
}

/// References for the VTOL cascade.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VtolRefs {
    /// Position reference (m, NED).
    pub p_ned: Vector3<f64>,
    /// Vertical-speed feed-forward (m/s, NED down +), e.g. a climb ramp.
    pub vz_ff: f64,
    /// Horizontal velocity of the reference (m/s, NED; z unused): the x/y
    /// loops damp the velocity *relative* to it, so a moving reference is
    /// followed without a lag of v·Td.
    pub v_ff_ned: Vector3<f64>,
    /// Heading φ_v (rad).
    pub heading: f64,
    /// With the wind laws (`[controller.wind]`): weathervane side-in, the
    /// heading reference starting from `heading` and then the controller's
    /// own (reported in [`VtolOutput::heading_ref`]). Ignored without them.
    pub weathervane: bool,
}

/// What the cascade measured and commanded, for plots and metrics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VtolOutput {
    /// Virtual inputs for the mixer.
    pub u: Virtual,
    /// The references the outer loops gave the attitude loops (rad).
    pub theta_v_ref: f64,
    /// The sideways tilt reference ψ_v (rad).
    pub psi_v_ref: f64,
    /// The vertical speed reference (m/s, down positive).
    pub vz_ref: f64,
    /// The roll-rate reference (rad/s): the heading loop's output.
    pub p_ref: f64,
    /// Heading reference flown (rad): the refs' one, or the weathervane's.
    pub heading_ref: f64,
}

/// Outer-loop design targets (see `VtolGains::tuned`).
pub const XY_OMEGA: f64 = 2.2;
/// Damping ratio of the x/y position loops.
pub const XY_ZETA: f64 = 0.8;
/// Proportional gain of the altitude loop ((m/s)/m).
pub const ALT_KP: f64 = 1.2;
/// Slow x/y integral (s), active within XY_ZONE (m) of the reference: it
/// trims out the steady lean against a wind without step overshoot.
pub const XY_TI: f64 = 6.0;
/// The zone (m) of XY_TI.
pub const XY_ZONE: f64 = 0.25;
/// ... and also beyond it once the aircraft has stopped short (m/s): a wind
/// needing more lean than 0.25 m of P error gives would otherwise leave a
/// steady offset of lean / |K|.
pub const XY_AT_REST_M_S: f64 = 0.05;

/// The VTOL controller with its loop memories.
#[derive(Debug, Clone)]
pub struct VtolController {
    theta_v: Pid,
    rate_p: Pid,
    psi_v: Pid,
    vz: Pid,
    x: Pid,
    y: Pid,
    z: Pid,
    heading: Option<Pid>,
    /// Wind-aware laws (`[controller.wind]`), none in calm-air missions.
    wind: Option<WindHover>,
    /// Heading measured at the last step (integrators follow its turns).
    last_heading: Option<f64>,
}

impl VtolController {
    /// The cascade of gains `g` at control period `ts` (calm-air laws).
    pub fn new(g: &VtolGains, ts: f64) -> Self {
        Self {
            theta_v: Pid::new(g.theta_v, ts),
            rate_p: Pid::new(g.rate_p, ts),
            psi_v: Pid::new(g.psi_v, ts),
            vz: Pid::new(g.vz, ts),
            x: Pid::new(g.x, ts),
            y: Pid::new(g.y, ts),
            z: Pid::new(g.z, ts),
            heading: g.heading.map(|h| Pid::new(h, ts)),
            wind: None,
            last_heading: None,
        }
    }

    /// Turns the wind-aware laws on (when `p.enabled`).
    pub fn with_wind(mut self, p: &WindParams, af: &Airframe) -> Self {
        if p.enabled {
            self.wind = Some(WindHover::new(p, af, self.x.ts));
        }
        self
    }

    /// The wind laws' state, if on.
    pub fn wind(&self) -> Option<&WindHover> {
        self.wind.as_ref()
    }

    /// The wind laws' state, if on, to change their settings in flight
    /// (the landing's weathervane floor on a rangefinder reading).
    pub fn wind_mut(&mut self) -> Option<&mut WindHover> {
        self.wind.as_mut()
    }

    /// Starts the aero-force estimate at `f_ned` (N), e.g. at a hand-over.
    pub fn preload_wind_force(&mut self, f_ned: Vector3<f64>) {
        if let Some(w) = &mut self.wind {
            w.observer.preload(f_ned);
            w.observer.restart();
        }
    }

    /// Clears every integral and derivative memory (e.g. at lift-off).
    pub fn reset(&mut self) {
        for pid in self.pids_mut() {
            pid.reset();
        }
        self.last_heading = None;
        if let Some(w) = &mut self.wind {
            w.observer.restart();
        }
    }

    fn pids_mut(&mut self) -> impl Iterator<Item = &mut Pid> {
        [
            &mut self.theta_v,
            &mut self.rate_p,
            &mut self.psi_v,
            &mut self.vz,
            &mut self.x,
            &mut self.y,
            &mut self.z,
        ]
        .into_iter()
        .chain(self.heading.as_mut())
    }

    /// Starts the vertical-speed integrator at collective throttle `u4`,
    /// so a hand-over from another controller is bumpless.
    pub fn preload_collective(&mut self, u4: f64) {
        self.vz.preload(u4);
    }

    /// The calm-air cascade (the paper's): position → attitude → rates.
    fn update_calm(&mut self, r: &VtolRefs, m: &Estimate) -> VtolOutput {
        let h = m.vertical.phi_v;
        let (s, c) = h.sin_cos();
        // Errors and velocities in the heading frame (x_h along the heading).
        // Rotating the error, not the absolute position, keeps a turning
        // heading from looking like motion.
        let to_h = |p: &Vector3<f64>| (c * p.x + s * p.y, -s * p.x + c * p.y);
        let (ex, ey) = to_h(&(r.p_ned - m.p_ned));
        let (vx, vy) = to_h(&(m.v_ned - r.v_ff_ned));
        let theta_v_ref = self.x.update_with_rate(ex, 0.0, vx);
        let psi_v_ref = self.y.update_with_rate(ey, 0.0, vy);
        let vz_ref = (self.z.update(r.p_ned.z, m.p_ned.z) + r.vz_ff)
            .clamp(self.z.gains.min, self.z.gains.max);
        let p_ref = match &mut self.heading {
            // Heading error wrapped so the short way round is taken.
            Some(pid) => pid.update(wrap_pi(r.heading - h), 0.0),
            None => 0.0,
        };
        let u = self.inner(theta_v_ref, psi_v_ref, p_ref, vz_ref, m);
        VtolOutput {
            u,
            theta_v_ref,
            psi_v_ref,
            vz_ref,
            p_ref,
            heading_ref: r.heading,
        }
    }

    /// `update` with the wind laws: lean feed-forward from the aero-force
    /// observer, lean limits around it, weathervane heading, and the x/y
    /// integrators turned with the heading (they hold a lean fixed in NED).
    /// The inner loops, the same with and without the wind laws: the
    /// vertical Euler angles, the heading rate and the vertical speed.
    fn inner(
        &mut self,
        theta_v_ref: f64,
        psi_v_ref: f64,
        p_ref: f64,
        vz_ref: f64,
        m: &Estimate,
    ) -> Virtual {
        Virtual {
            u1: self.psi_v.update(psi_v_ref, m.vertical.psi_v),
            u2: self.theta_v.update(theta_v_ref, m.vertical.theta_v),
            u3: self.rate_p.update(p_ref, m.w_body.x),
            u4: self.vz.update(vz_ref, m.v_ned.z),
        }
    }

    fn update_in_wind(&mut self, r: &VtolRefs, m: &Estimate) -> VtolOutput {
        let h = m.vertical.phi_v;
        if let Some(h0) = self.last_heading {
            let (s, c) = wrap_pi(h - h0).sin_cos();
            let (ix, iy) = (self.x.integral(), self.y.integral());
            self.x.set_integral(c * ix + s * iy);
            self.y.set_integral(-s * ix + c * iy);
        }
        self.last_heading = Some(h);
        let w = self.wind.as_mut().expect("wind laws on");
        // The rangefinder's height on sensors (`Estimate::height_m`).
        let height = m.height_m;
        if height <= 0.01 {
            // On the ground the observer would see the ground's reaction.
            w.observer.restart();
            w.observer.preload(Vector3::zeros());
        }
        let (th_w, ps_w) = w.wind_lean(h);
        // Near the ground the lean is capped at what a touch-down survives:
        // the aircraft may drift a little, but lands upright.
        // On sensors without a rangefinder reading (a measured specific
        // force, the navigation altitude) the height is uncertain by about
        // the margin: the cap starts that much higher.
        let cap_height = match m.f_body {
            Some(_) if !m.height_ranged => {
                w.params.touchdown_height_m + w.params.estimated_height_margin_m
            }
            _ => w.params.touchdown_height_m,
        };
        let lim = if height < cap_height {
            w.lean_limit
                .min(w.params.touchdown_max_lean_deg.to_radians())
        } else {
            w.lean_limit
        };
        let mut heading_ref = r.heading;
        let mut rate_ff = 0.0;
        w.weathervane = r.weathervane && w.params.weathervane;
        if !w.weathervane {
            w.heading_ref = None;
        } else {
            let hr = w.heading_ref.get_or_insert(r.heading);
            if height > w.params.weathervane_min_height_m {
                rate_ff = weathervane_rate(&w.params, th_w, ps_w);
                *hr = wrap_pi(*hr + rate_ff * self.x.ts);
            }
            heading_ref = *hr;
        }
        let (s, c) = h.sin_cos();
        let to_h = |p: &Vector3<f64>| (c * p.x + s * p.y, -s * p.x + c * p.y);
        let (ex, ey) = to_h(&(r.p_ned - m.p_ned));
        let (vx, vy) = to_h(&(m.v_ned - r.v_ff_ned));
        let theta_v_ref =
            (th_w.clamp(-lim, lim) + self.x.update_with_rate(ex, 0.0, vx)).clamp(-lim, lim);
        let psi_v_ref =
            (ps_w.clamp(-lim, lim) + self.y.update_with_rate(ey, 0.0, vy)).clamp(-lim, lim);
        let vz_ref = (self.z.update(r.p_ned.z, m.p_ned.z) + r.vz_ff)
            .clamp(self.z.gains.min, self.z.gains.max);
        // The weathervane's rate goes straight to the rate loop as well, so
        // the heading follows its reference without the heading loop's lag.
        let p_ref = rate_ff
            + match &mut self.heading {
                Some(pid) => pid.update(wrap_pi(heading_ref - h), 0.0),
                None => 0.0,
            };
        let u = self.inner(theta_v_ref, psi_v_ref, p_ref, vz_ref, m);
        let w = self.wind.as_mut().expect("wind laws on");
        w.observer.update(&m.v_ned, &m.q, &u, m.f_body.as_ref());
        VtolOutput {
            u,
            theta_v_ref,
            psi_v_ref,
            vz_ref,
            p_ref,
            heading_ref,
        }
    }
}

impl Controller for VtolController {
    /// One step of the calm-air cascade, or of the wind laws' when on.
    fn update(&mut self, refs: &Refs, m: &Estimate) -> ControlStep {
        let out = if self.wind.is_some() {
            self.update_in_wind(&refs.vtol, m)
        } else {
            self.update_calm(&refs.vtol, m)
        };
        ControlStep::new(out.u, false, ControlLog::Vtol(out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_effectiveness_matches_section_3() {
        let e = HoverEffectiveness::of(&Airframe::default());
        assert!((e.r_dot_u1 - 137.5).abs() < 0.1, "{}", e.r_dot_u1);
        assert!((e.q_dot_u2 + 61.3).abs() < 0.1, "{}", e.q_dot_u2);
        assert!((e.p_dot_u3 - 38.5).abs() < 0.1, "{}", e.p_dot_u3);
        assert!((e.z_ddot_u4 - 26.2).abs() < 0.1, "{}", e.z_ddot_u4);
    }

    #[test]
    fn pole_placement_reproduces_the_reference_theta_design() {
        // vskye-model.md: ω 8, ζ 0.7, pole at −3 on θ̈ = −61.3 u2 →
        // Kc −1.593, Ti 0.508, Td 0.1455.
        let (kc, ti, td) = pid_for_double_integrator(-61.3, 8.0, 0.7, 3.0);
        assert!(
            (kc + 1.593).abs() < 1e-3 && (ti - 0.508).abs() < 1e-3 && (td - 0.1455).abs() < 1e-4
        );
    }
}
