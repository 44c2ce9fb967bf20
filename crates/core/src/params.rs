//! Airframe and simulation parameters as data.
//!
//! Every value has a V-Skye default (from `vskye-model.md` §3) and can be
//! overridden from TOML (`--airframe FILE` or an `[airframe]` table in a
//! mission). Values the paper does not publish are marked *estimate*.

use crate::problem::{Problem, Problems, Validate};
use serde::{Deserialize, Serialize};

/// Physical parameters of the airframe, its rotors and its actuators.
///
/// Units are SI; angle-valued fields carry their unit in the name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Airframe {
    /// Total mass (kg): 2 × 0.071 motors + 0.19043 foam + 0.416 rest.
    pub mass_kg: f64,
    /// Gravity (m/s²).
    pub gravity_m_s2: f64,
    /// Inertia about X_B, the nose axis (kg·m²).
    pub ixx: f64,
    /// Inertia about Y_B, the span axis (kg·m²).
    pub iyy: f64,
    /// Inertia about Z_B, the belly axis (kg·m²).
    pub izz: f64,
    /// Product of inertia in the symmetry plane (kg·m²).
    pub ixz: f64,
    /// Rotor hubs behind the CG along -X_B (m).
    pub rotor_x_m: f64,
    /// Rotor hubs either side of the centre line (m).
    pub rotor_y_m: f64,
    /// Thrust per unit throttle, per rotor (N).
    pub k_thrust_n: f64,
    /// Reaction torque per unit throttle, per rotor (N·m).
    pub k_torque_nm: f64,
    /// Build imperfection: each rotor's thrust, and with it its reaction
    /// torque, is this factor times the nominal `k_thrust_n`/`k_torque_nm`
    /// (`[right, left]`; 1 = nominal; props and motors match to ±3–5 %).
    pub thrust_scale: [f64; 2],
    /// Build imperfection: servo zero error (deg, `[right, left]`). The
    /// rotor's true tilt is the actuated λ plus this offset (typically
    /// ±0.5–1°); the servo limit applies to the actuated λ.
    pub tilt_offset_deg: [f64; 2],
    /// Build imperfection: the CG lies this far to the right (+Y_B) of the
    /// rotors' and the wing's midplane (m). The body frame stays at the
    /// CG: the rotor hubs sit at y = ±rotor_y_m − cg_y_m and the
    /// aerodynamic centre at y = −cg_y_m.
    pub cg_y_m: f64,
    /// Air density (kg/m³). *estimate* (ISA sea level).
    pub air_density: f64,
    /// Wing reference area (m²). *estimate* (1.2 m × 0.5 m triangle).
    pub wing_area_m2: f64,
    /// Wing span (m).
    pub span_m: f64,
    /// Mean aerodynamic chord (m).
    pub chord_m: f64,
    /// Lift-curve slope at α = 0 (1/rad). *estimate*.
    pub cl_alpha_per_rad: f64,
    /// Stall angle of attack (deg); C_L peaks there.
    pub alpha_stall_deg: f64,
    /// Zero-lift drag coefficient. *estimate*.
    pub cd0: f64,
    /// Induced-drag factor K in C_D = C_D0 + K C_L². *estimate*.
    pub k_induced: f64,
    /// Flat-plate broadside drag coefficient (0 recovers the paper). *estimate*.
    pub cd90: f64,
    /// Aerodynamic centre behind the CG (m). *estimate*.
    pub x_ac_m: f64,
    /// Tilt servo range |λ| ≤ this (rad). *estimate*.
    pub tilt_limit_rad: f64,
    /// First-order tilt servo time constant (s); 0 = ideal.
    pub servo_tau_s: f64,
    /// Tilt servo rate limit (rad/s); 0 = unlimited.
    pub servo_rate_rad_s: f64,
    /// First-order motor (throttle) time constant (s); 0 = ideal.
    pub motor_tau_s: f64,
    /// Time a rotor needs to reverse its sense of rotation (s), with no
    /// thrust meanwhile; 0 = instantaneous.
    pub reversal_time_s: f64,
    /// Touchdown faster than this (m/s, Earth-down speed) is a crash.
    pub crash_speed_m_s: f64,
    /// Touchdown with the nose more than this from straight down (deg) is a crash.
    pub crash_tilt_deg: f64,
}

impl Default for Airframe {
    fn default() -> Self {
        Self {
            mass_kg: 0.74843,
            gravity_m_s2: 9.81,
            ixx: 0.033418,
            iyy: 0.016478,
            izz: 0.049882,
            ixz: 4.71e-6,
            rotor_x_m: 0.275,
            rotor_y_m: 0.35,
            k_thrust_n: 9.8,
            k_torque_nm: 0.1585,
            thrust_scale: [1.0, 1.0],
            tilt_offset_deg: [0.0, 0.0],
            cg_y_m: 0.0,
            air_density: 1.225,
            wing_area_m2: 0.30,
            span_m: 1.2,
            chord_m: 0.333,
            cl_alpha_per_rad: 4.0,
            alpha_stall_deg: 10.0,
            cd0: 0.03,
            k_induced: 0.083,
            cd90: 1.2,
            x_ac_m: 0.008,
            tilt_limit_rad: 0.7,
            servo_tau_s: 0.0,
            servo_rate_rad_s: 0.0,
            motor_tau_s: 0.0,
            reversal_time_s: 0.0,
            crash_speed_m_s: 3.0,
            crash_tilt_deg: 35.0,
        }
    }
}

impl Airframe {
    /// Throttle magnitude per rotor that balances the weight: m g / 2 k_T.
    pub fn hover_throttle(&self) -> f64 {
        self.mass_kg * self.gravity_m_s2 / (2.0 * self.k_thrust_n)
    }

    /// No servo or motor lag, rate limit or reversal time: the actual
    /// actuator positions are the commands.
    pub fn ideal_actuators(&self) -> bool {
        self.servo_tau_s <= 0.0
            && self.servo_rate_rad_s <= 0.0
            && self.motor_tau_s <= 0.0
            && self.reversal_time_s <= 0.0
    }

    /// Maximum lift coefficient, reached at the stall angle.
    pub fn cl_max(&self) -> f64 {
        // C_L = C_Lmax sin(k α) with k α_s = 90°, slope k C_Lmax at zero.
        self.cl_alpha_per_rad * self.alpha_stall_deg.to_radians() / std::f64::consts::FRAC_PI_2
    }

    /// Level-flight stall speed (m/s) at C_Lmax.
    pub fn stall_speed_m_s(&self) -> f64 {
        (2.0 * self.mass_kg * self.gravity_m_s2
            / (self.air_density * self.wing_area_m2 * self.cl_max()))
        .sqrt()
    }
}

impl Validate for Airframe {
    /// Checks that the values describe a flyable rigid body.
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self;
            positive[mass_kg, gravity_m_s2, ixx, iyy, izz, k_thrust_n, air_density,
                wing_area_m2, span_m, chord_m, alpha_stall_deg, tilt_limit_rad,
                crash_speed_m_s, crash_tilt_deg],
        );
        // The product of inertia may have either sign.
        crate::require!(
            out,
            path,
            self.ixz,
            |v| v.is_finite(),
            "must be a finite number, got {v}"
        );
        crate::check_fields!(out, path, self;
            non_negative[rotor_x_m, rotor_y_m, k_torque_nm, cl_alpha_per_rad, cd0, k_induced,
                cd90, servo_tau_s, servo_rate_rad_s, motor_tau_s, reversal_time_s],
            finite[x_ac_m, cg_y_m],
        );
        for i in 0..2 {
            let field = |name: &str| crate::problem::join(path, &format!("{name}[{i}]"));
            out.positive(&field("thrust_scale"), self.thrust_scale[i]);
            out.finite(&field("tilt_offset_deg"), self.tilt_offset_deg[i]);
        }
        crate::require!(
            out,
            path,
            self.alpha_stall_deg,
            |v| v < 90.0,
            "must be below 90, got {v}"
        );
        // The inertia tensor must be positive definite.
        if self.ixx * self.izz <= self.ixz * self.ixz {
            out.push(
                path,
                "ixx·izz must exceed ixz² (inertia not positive definite)",
            );
        }
    }
}

/// Integration and control timing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Timing {
    /// Physics (RK4) step (s).
    pub physics_dt_s: f64,
    /// Control period (s); every PID runs at this rate.
    pub control_period_s: f64,
}

impl Default for Timing {
    fn default() -> Self {
        Self {
            physics_dt_s: 0.001,
            control_period_s: 0.02,
        }
    }
}

impl Timing {
    /// Physics steps per control step; the control period must be a whole
    /// multiple of the physics step so time can be counted exactly.
    pub fn substeps(&self) -> Result<u32, Problem> {
        let mut out = Problems::new();
        self.validate("timing", &mut out);
        out.into_result()?;
        let n = self.control_period_s / self.physics_dt_s;
        let r = n.round();
        if r < 1.0 || (n - r).abs() > 1e-9 * n.max(1.0) {
            return Err(Problem::new(
                "timing.control_period_s",
                format!(
                    "({}) must be a whole multiple of physics_dt_s ({})",
                    self.control_period_s, self.physics_dt_s
                ),
            ));
        }
        Ok(r as u32)
    }
}

impl Validate for Timing {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; positive[physics_dt_s, control_period_s]);
    }
}

/// ", did you mean `x`?" for the nearest known name, if close enough.
pub fn suggest(word: &str, known: &[&str]) -> String {
    known
        .iter()
        .map(|k| (strsim::jaro_winkler(word, k), k))
        .filter(|(s, _)| *s > 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(String::new(), |(_, k)| format!(", did you mean `{k}`?"))
}

/// Test support shared by the parameter tables' tests.
#[cfg(test)]
pub(crate) mod test_support {
    /// The table's defaults pass `validate`, survive a TOML round trip and
    /// an unknown key is refused; returns the defaults.
    pub(crate) fn assert_table_round_trips<P>() -> P
    where
        P: crate::problem::Validate
            + Default
            + PartialEq
            + std::fmt::Debug
            + serde::Serialize
            + serde::de::DeserializeOwned,
    {
        let p = P::default();
        p.check("").unwrap();
        let text = toml::to_string(&p).unwrap();
        assert_eq!(toml::from_str::<P>(&text).unwrap(), p);
        assert!(toml::from_str::<P>("bogus = 1").is_err());
        p
    }
}
