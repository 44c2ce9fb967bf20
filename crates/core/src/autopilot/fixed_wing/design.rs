//! The fixed-wing gains and their design by pole placement on the
//! linearised level-flight models (see `FixedWingGains::design`).

use super::*;
use crate::control::design::{place_pid_or_faster, PlacementError};
use crate::control::Allocator;
use crate::problem::{Problems, Validate};
use crate::trim::TrimError;

/// Gains of the fixed-wing cascade. Angles in rad, accelerations in rad/s².
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedWingGains {
    /// Body-x attitude error → roll acceleration demand.
    pub roll: PidGains,
    /// Body-y attitude error → pitch acceleration demand (its integral
    /// holds the trim moment that balances the wing's, −x_AC·L).
    pub pitch: PidGains,
    /// Body-z attitude error (≈ sideslip) → yaw acceleration demand.
    pub yaw: PidGains,
    /// Airspeed → collective throttle u4 (offset = trim throttle, min =
    /// the throttle floor).
    pub airspeed: PidGains,
    /// Altitude → pitch reference about the α feed-forward.
    pub altitude: PidGains,
    /// Course error (wrapped) → roll reference.
    pub bearing: PidGains,
    /// Trim used for the feed-forwards and the design (m/s, rad).
    pub trim_airspeed_m_s: f64,
    /// Angle of attack at that trim (rad).
    pub trim_alpha_rad: f64,
    /// Rotor pitch acceleration (rad/s²) that balances the wing's pitching
    /// moment in level flight (≈ x_AC·m g / I_yy, the same at any speed
    /// since L ≈ W): where the pitch integral starts.
    pub trim_pitch_accel_rad_s2: f64,
    /// Minimum throttle of each motor (pushing): keeps tilt authority and
    /// never asks for a reversal.
    pub motor_floor: f64,
    /// Rate limits of the roll and pitch references (rad/s), so a bearing
    /// or altitude step does not kick the D terms.
    pub roll_ref_rate_rad_s: f64,
    /// Rate limit of the pitch reference (rad/s).
    pub pitch_ref_rate_rad_s: f64,
    /// Below this airspeed (m/s) the yaw reference holds the bearing
    /// instead of following the (meaningless) sideslip; full sideslip
    /// tracking is reached at twice it.
    pub sideslip_min_airspeed_m_s: f64,
    /// Stall guard: the pitch reference is capped at γ + this · cos φ, so
    /// the angle of attack it asks for stays below stall (rad).
    pub alpha_guard_rad: f64,
    /// Attitude authority before airspeed: when the demand does not fit
    /// the tilt and differential-throttle limits at the airspeed loop's
    /// throttle (the tilt moments scale with thrust), the collective is
    /// raised to the lowest value at which it fits, at most to this.
    #[serde(default = "defaults::max_boost_throttle")]
    pub max_boost_throttle: f64,
    /// Time constant (s) with which a boost returns to the airspeed loop.
    #[serde(default = "defaults::boost_release_s")]
    pub boost_release_s: f64,
    /// The roll and pitch references are kept within this of the measured
    /// attitude (rad): after an upset they restart from the aircraft and
    /// slew back, so the demand stays within what the rotors can give.
    #[serde(default = "defaults::max_tracking_error_rad")]
    pub max_tracking_error_rad: f64,
    /// Speed protection (airspeed loop in control): above the airspeed
    /// reference + `speed_margin_m_s` the descent the altitude loop may ask
    /// for shrinks, to none `speed_band_m_s` further up (the throttle is at
    /// its floor: descending would only speed up); below the reference −
    /// margin the climb shrinks likewise.
    #[serde(default = "defaults::speed_margin_m_s")]
    pub speed_margin_m_s: f64,
    /// Width of the band (m/s) over which that climb limit fades in.
    #[serde(default = "defaults::speed_band_m_s")]
    pub speed_band_m_s: f64,
    /// Reference model of the roll reference: critically damped at this
    /// bandwidth (rad/s), its rate limited by `roll_ref_rate_rad_s` and its
    /// acceleration by `roll_ref_accel_rad_s2` (rad/s²), so that the demand
    /// a turn entry makes is one the rotors can give at cruise thrust (a
    /// plain rate limit kicks the D term with ≈ 12 rad/s²). The pitch
    /// reference keeps its rate limit only: the paper's transition pulls
    /// out of the nose-down dive along it.
    #[serde(default = "defaults::ref_omega_rad_s")]
    pub ref_omega_rad_s: f64,
    /// Acceleration limit of the roll reference (rad/s²), see above.
    #[serde(default = "defaults::roll_ref_accel_rad_s2")]
    pub roll_ref_accel_rad_s2: f64,
}

/// Serde defaults of the fields added after the first gain files: the
/// design's values for every airframe.
mod defaults {
    pub fn max_boost_throttle() -> f64 {
        0.3
    }
    pub fn boost_release_s() -> f64 {
        0.3
    }
    pub fn max_tracking_error_rad() -> f64 {
        0.25
    }
    pub fn speed_margin_m_s() -> f64 {
        1.0
    }
    pub fn speed_band_m_s() -> f64 {
        2.0
    }
    pub fn ref_omega_rad_s() -> f64 {
        4.0
    }
    pub fn roll_ref_accel_rad_s2() -> f64 {
        3.0
    }
}

/// Closed-loop targets of the design, all rerunnable on any airframe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FwDesignSpec {
    /// Trim airspeed the loops are designed at (m/s).
    pub airspeed_m_s: f64,
    /// Attitude loops: dominant pair (ω rad/s, ζ) and the third real pole (rad/s).
    pub roll: (f64, f64, f64),
    /// Pitch loop: (ω, ζ, real pole).
    pub pitch: (f64, f64, f64),
    /// Sideslip (yaw) loop: (ω, ζ, real pole).
    pub yaw: (f64, f64, f64),
    /// Airspeed PI: (ω, ζ) on the first-order speed model.
    pub airspeed: (f64, f64),
    /// Altitude PI: (ω, ζ) on ḣ = V·θ.
    pub altitude: (f64, f64),
    /// Course P: closed-loop pole (rad/s) on χ̇ = (g/V)·φ.
    pub bearing_pole: f64,
    /// Bank limit (rad), pitch-reference band about the feed-forward (rad).
    pub max_bank_rad: f64,
    /// Pitch-reference band about the feed-forward (rad).
    pub max_pitch_offset_rad: f64,
    /// Throttle floor per motor and overall ceiling of u4.
    pub motor_floor: f64,
    /// Ceiling of u4.
    pub max_throttle: f64,
    /// Lowest collective the airspeed loop may command: above the motor
    /// floor, so differential throttle (yaw) keeps some authority.
    pub min_throttle: f64,
}

impl Default for FwDesignSpec {
    fn default() -> Self {
        Self {
            airspeed_m_s: 15.0,
            roll: (6.0, 0.8, 3.0),
            pitch: (10.0, 0.6, 3.0),
            yaw: (6.0, 0.8, 3.0),
            airspeed: (0.8, 1.0),
            altitude: (0.5, 1.0),
            bearing_pole: 0.8,
            max_bank_rad: 30f64.to_radians(),
            max_pitch_offset_rad: 10f64.to_radians(),
            motor_floor: 0.03,
            max_throttle: 0.9,
            min_throttle: 0.045,
        }
    }
}

/// The models the design used and where it put the closed-loop poles.
#[derive(Debug, Clone, PartialEq)]
pub struct FwDesignReport {
    /// θ/a_q, φ/a_p, −β/a_r: attitude plants seen through the allocation.
    pub pitch_plant: TransferFunction,
    /// φ/a_p.
    pub roll_plant: TransferFunction,
    /// −β/a_r.
    pub yaw_plant: TransferFunction,
    /// Speed model V̇ = b·u4 − a·(V − V₀): (b, a).
    pub speed_model: (f64, f64),
    /// All closed-loop poles of each attitude loop (continuous time).
    pub pitch_poles: Vec<Complex<f64>>,
    /// The roll loop's poles.
    pub roll_poles: Vec<Complex<f64>>,
    /// The yaw loop's poles.
    pub yaw_poles: Vec<Complex<f64>>,
    /// The (ω, ζ, real pole) placed in pitch, roll and yaw: the spec's, or
    /// the faster placement where the spec's has no ISA PID
    /// (`control::design::place_pid_or_faster`).
    pub placed: [(f64, f64, f64); 3],
}

/// Why the fixed-wing design cannot run on an airframe.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FwDesignError {
    /// No level trim at the design airspeed.
    #[error(transparent)]
    Trim(#[from] TrimError),
    /// The rotors cannot produce every body acceleration at the trim.
    #[error("rotor moment map is singular at the trim")]
    SingularAllocation,
    /// An attitude loop's pole placement failed.
    #[error(transparent)]
    Placement(#[from] PlacementError),
}

/// The input column of the linear model for a unit angular-acceleration
/// demand about body axis `k`, through the allocation at the trim.
fn allocated_column(
    lin: &Linearisation,
    alloc: &Allocator,
    k: usize,
) -> Result<SVector<f64, NX>, FwDesignError> {
    let u0 = lin.trim.virtual_inputs();
    let b_inv = alloc
        .effectiveness(&u0)
        .try_inverse()
        .ok_or(FwDesignError::SingularAllocation)?;
    let du = b_inv.column(k).into_owned();
    let b3 = lin.b.fixed_columns::<3>(0);
    Ok(b3 * du)
}

/// The level trim of `af` at `airspeed` (m/s), its linearisation, and the
/// attitude plants θ/a_q, φ/a_p, −β/a_r seen through the allocation
/// `alloc` (the autopilot's: its model's effectiveness inverted at the
/// trim), as the design and `autopilot::margins` use them.
pub fn attitude_plants(
    af: &Airframe,
    alloc: &Allocator,
    airspeed: f64,
) -> Result<(crate::trim::TrimPoint, Linearisation, [TransferFunction; 3]), FwDesignError> {
    let trim = level_trim(af, airspeed)?;
    let lin = linearise(af, &trim);
    let plant = |out: Output, k: usize, label: &str| -> Result<TransferFunction, FwDesignError> {
        let col = allocated_column(&lin, alloc, k)?;
        Ok(lin.siso_with_input(af, out, &col, label))
    };
    let pitch_plant = plant(Output::Pitch, 1, "a_q")?;
    let roll_plant = plant(Output::Roll, 0, "a_p")?;
    let mut yaw_plant = plant(Output::Sideslip, 2, "a_r")?;
    // y = −β so that the loop error 0 − y = β asks for +r.
    yaw_plant.num.iter_mut().for_each(|c| *c = -*c);
    yaw_plant.name = "-beta/a_r".into();
    yaw_plant.label = "-beta".into();
    Ok((trim, lin, [pitch_plant, roll_plant, yaw_plant]))
}

/// The speed model V̇ = b·u4 − a·ΔV along the trim velocity (attitude
/// held): (b, a).
pub fn speed_model(trim: &crate::trim::TrimPoint, lin: &Linearisation) -> (f64, f64) {
    let v0 = trim.state.v_body;
    let vhat = v0 / v0.norm();
    let a_vv = lin.a.fixed_view::<3, 3>(3, 3);
    let b_v = vhat.dot(&lin.b.fixed_view::<3, 1>(3, 3).into_owned());
    let a_v = -vhat.dot(&(a_vv * vhat));
    (b_v, a_v)
}

impl FixedWingGains {
    /// This project's default: [`FixedWingGains::design`] with
    /// [`FwDesignSpec::default`] (15 m/s trim).
    pub fn tuned(af: &Airframe) -> Result<Self, FwDesignError> {
        Self::design(af, &FwDesignSpec::default()).map(|(g, _)| g)
    }

    /// Designs every loop from the model of `af` (rerunnable):
    ///
    /// 1. trim and linearise the full model at the spec airspeed
    ///    (`trim::level_trim`, `trim::linearise`);
    /// 2. attitude plants seen through the allocation (a unit acceleration
    ///    demand about one body axis): θ/a_q, φ/a_p and −β/a_r (the yaw loop
    ///    regulates the sideslip); on each, a PID by exact placement of a
    ///    pair (ω, ζ) and a real pole, or where that pair is slower than the
    ///    airframe's own short period (an aerodynamic centre ≳ 10 mm behind
    ///    the CG stiffens it past the 10 rad/s pitch target), the faster
    ///    placement of [`place_pid_or_faster`];
    /// 3. airspeed: PI on the first-order speed model V̇ = b·u4 − a·ΔV
    ///    taken from the linearisation along the trim velocity, closed-loop
    ///    s² + 2ζω s + ω²;
    /// 4. altitude: PI on ḣ = V·θ (the pitch loop fast against it), same
    ///    polynomial;
    /// 5. course: P on χ̇ = (g/V)·φ, pole at −bearing_pole.
    pub fn design(
        af: &Airframe,
        spec: &FwDesignSpec,
    ) -> Result<(Self, FwDesignReport), FwDesignError> {
        let alloc = Allocator::new(af);
        let (trim, lin, [pitch_plant, roll_plant, yaw_plant]) =
            attitude_plants(af, &alloc, spec.airspeed_m_s)?;

        // Demand limit far above what the rotors can give at cruise (≈ 16
        // rad/s² in pitch): the allocation's actuator limits bind first, the
        // PID limit only bounds the integrals.
        let acc_lim = 200.0;
        let att = |tf: &TransferFunction, target: (f64, f64, f64)| {
            place_pid_or_faster(tf, target).map(|(p, placed)| {
                let g = PidGains::new(p.kc, p.ti, p.td, -acc_lim, acc_lim);
                (g, p.poles, placed)
            })
        };
        let (pitch, pitch_poles, pitch_placed) = att(&pitch_plant, spec.pitch)?;
        let (roll, roll_poles, roll_placed) = att(&roll_plant, spec.roll)?;
        let (yaw, yaw_poles, yaw_placed) = att(&yaw_plant, spec.yaw)?;

        // Speed model along the trim velocity direction v̂ (attitude held).
        let (b_v, a_v) = speed_model(&trim, &lin);
        let (w, z) = spec.airspeed;
        let kc = (2.0 * z * w - a_v) / b_v;
        let ti = b_v * kc / (w * w);
        let floor_u4 = spec.min_throttle;
        let airspeed =
            PidGains::new(kc, ti, 0.0, floor_u4, spec.max_throttle).with_offset(trim.delta);

        let v = spec.airspeed_m_s;
        let (w, z) = spec.altitude;
        let altitude = PidGains::new(
            2.0 * z * w / v,
            2.0 * z / w,
            0.0,
            -spec.max_pitch_offset_rad,
            spec.max_pitch_offset_rad,
        );
        let bearing = PidGains::new(
            spec.bearing_pole * v / af.gravity_m_s2,
            0.0,
            0.0,
            -spec.max_bank_rad,
            spec.max_bank_rad,
        );

        let gains = Self {
            roll,
            pitch,
            yaw,
            airspeed,
            altitude,
            bearing,
            trim_airspeed_m_s: v,
            trim_alpha_rad: trim.alpha_rad,
            trim_pitch_accel_rad_s2: alloc.rotor_accel(&trim.virtual_inputs()).y,
            motor_floor: spec.motor_floor,
            roll_ref_rate_rad_s: 1.0,
            pitch_ref_rate_rad_s: 0.5,
            sideslip_min_airspeed_m_s: 0.5 * af.stall_speed_m_s(),
            alpha_guard_rad: 0.8 * af.alpha_stall_deg.to_radians(),
            max_boost_throttle: defaults::max_boost_throttle(),
            boost_release_s: defaults::boost_release_s(),
            max_tracking_error_rad: defaults::max_tracking_error_rad(),
            speed_margin_m_s: defaults::speed_margin_m_s(),
            speed_band_m_s: defaults::speed_band_m_s(),
            ref_omega_rad_s: defaults::ref_omega_rad_s(),
            roll_ref_accel_rad_s2: defaults::roll_ref_accel_rad_s2(),
        };
        let report = FwDesignReport {
            pitch_plant,
            roll_plant,
            yaw_plant,
            speed_model: (b_v, a_v),
            pitch_poles,
            roll_poles,
            yaw_poles,
            placed: [pitch_placed, roll_placed, yaw_placed],
        };
        Ok((gains, report))
    }
}

impl Validate for FixedWingGains {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self;
            table[roll, pitch, yaw, airspeed, altitude, bearing],
            positive[trim_airspeed_m_s, roll_ref_rate_rad_s, pitch_ref_rate_rad_s,
                boost_release_s, max_tracking_error_rad, speed_band_m_s, ref_omega_rad_s,
                roll_ref_accel_rad_s2],
        );
        crate::require!(
            out,
            path,
            self.motor_floor,
            |v| v.is_finite() && (0.0..0.5).contains(&v),
            "must be in [0, 0.5), got {v}"
        );
        crate::require!(
            out,
            path,
            self.max_boost_throttle,
            |v| v.is_finite() && (0.0..=1.0).contains(&v),
            "must be in [0, 1], got {v}"
        );
        crate::require!(
            out,
            path,
            self.speed_margin_m_s,
            |v| v.is_finite() && v >= 0.0,
            "must be ≥ 0, got {v}"
        );
        crate::require!(
            out,
            path,
            self.alpha_guard_rad,
            |v| v.is_finite() && v > 0.0,
            "must be > 0, got {v}"
        );
        crate::check_fields!(out, path, self;
            finite_number[trim_alpha_rad, trim_pitch_accel_rad_s2],
            non_negative[sideslip_min_airspeed_m_s],
        );
    }
}
