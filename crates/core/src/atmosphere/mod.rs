//! The air the aircraft flies in: mean wind with optional shear, Dryden
//! turbulence (MIL-F-8785C) and discrete 1-cosine gusts, built from the
//! mission's `[wind]` ([`WindSpec`]) and seed.
//!
//! How the simulation uses it:
//! - [`Atmosphere::from_spec`] gives `None` for steady air (no turbulence,
//!   gusts or shear): the flight keeps today's constant-wind path, bit for
//!   bit. Otherwise call [`Atmosphere::wind_ned`] once per control step
//!   (Ts = 0.02 s by default) *before* the physics substeps and hold the
//!   returned total over the RK4 substeps of that step, like the actuator
//!   command. The turbulence is band-limited far below 25 Hz for this
//!   aircraft (corners ≤ 0.25 Hz at 10 m AGL, 15 m/s), so holding it for
//!   20 ms loses nothing; every filter step is exact for the `dt_s` it is
//!   given, so another control rate needs no other change.
//! - The turbulence has its own random stream ([`ATMOSPHERE_STREAM`]) of
//!   `ChaCha8Rng` seeded with the mission seed (its keystream generated in
//!   this crate by `rng::StreamRng`, word for word the same, so the
//!   dev profile does not pay for `rand_chacha` compiled at opt-level 0): processes added later with
//!   other stream ids do not change it, and the same seed gives the same
//!   air bit for bit.
//!
//! Turbulence axes: u along the horizontal velocity of the aircraft
//! relative to the mean wind (flying north at 15 m/s in calm air, u is
//! north), v horizontal to its right, w down. See [`Atmosphere::wind_ned`]
//! for the hover rule.

pub(crate) mod dryden;
pub(crate) mod gust;
pub(crate) mod shear;
pub mod spec;

pub(crate) use dryden::{dryden_scales, DrydenFilter};
pub(crate) use shear::Shear;
pub use spec::{GustSpec, ShearLaw, ShearSpec, TurbulenceLevel, WindSpec};

use crate::rng::StreamRng;
use nalgebra::Vector3;

/// The ChaCha stream id of the turbulence ("ATMO").
pub const ATMOSPHERE_STREAM: u64 = 0x4154_4d4f;
/// Below this horizontal speed relative to the mean wind (m/s) the u axis
/// is not taken from the velocity (its direction is noise): it is held.
pub const AXIS_MIN_SPEED_M_S: f64 = 0.5;
/// Fastest turn of the u axis (rad/s). When the aircraft sets off in a new
/// direction after hovering, the axes swing round at this rate instead of
/// jumping, which would rotate the turbulence vector in one step (a
/// several-m/s step gust that the standard does not contain). Well above
/// the fixed-wing turn rates (≈ 0.35 rad/s), so turns are followed.
pub const AXIS_MAX_RATE_RAD_S: f64 = 1.0;

/// The air at the aircraft, split for plots (m/s, NED).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WindSample {
    /// Mean wind at the aircraft's height (shear applied).
    pub mean_ned: Vector3<f64>,
    /// Dryden turbulence.
    pub turbulence_ned: Vector3<f64>,
    /// Sum of the active gusts.
    pub gust_ned: Vector3<f64>,
}

impl WindSample {
    /// Total velocity of the air: what the aerodynamics sees.
    pub fn total_ned(&self) -> Vector3<f64> {
        self.mean_ned + self.turbulence_ned + self.gust_ned
    }
}

/// Turbulence generator state.
#[derive(Debug, Clone)]
struct Turbulence {
    w20_m_s: f64,
    speed_floor_m_s: f64,
    filter: DrydenFilter,
    rng: StreamRng,
    /// Azimuth of the u axis from north (rad); `None` until first set.
    axis_rad: Option<f64>,
    /// (axis, sin, cos) of the last rotation: a held axis (hover) reuses it.
    axis_sin_cos: (f64, f64, f64),
}

/// The atmosphere of one flight.
#[derive(Debug, Clone)]
pub struct Atmosphere {
    mean_ref_ned: Vector3<f64>,
    shear: Option<Shear>,
    gusts: Vec<GustSpec>,
    turbulence: Option<Turbulence>,
    last: WindSample,
}

impl Atmosphere {
    /// `None` when the spec is steady air (today's constant-wind path);
    /// the spec must have passed its validation ([`crate::problem::Validate`]).
    pub fn from_spec(spec: &WindSpec, seed: u64) -> Option<Self> {
        (!spec.is_steady()).then(|| Self::new(spec, seed))
    }

    /// Always builds (steady air too), for tests and tools.
    pub fn new(spec: &WindSpec, seed: u64) -> Self {
        let turbulence = spec.w20().map(|w20| {
            let mut rng = StreamRng::new(seed, ATMOSPHERE_STREAM);
            Turbulence {
                w20_m_s: w20,
                speed_floor_m_s: spec.turbulence_speed_floor_m_s,
                filter: DrydenFilter::stationary(&mut rng),
                rng,
                axis_rad: None,
                axis_sin_cos: (0.0, 0.0, 1.0),
            }
        });
        let mean_ref_ned = Vector3::from(spec.velocity_ned);
        Atmosphere {
            mean_ref_ned,
            shear: spec.shear.as_ref().map(Shear::from_spec),
            gusts: spec.gusts.clone(),
            turbulence,
            last: WindSample {
                mean_ned: mean_ref_ned,
                ..WindSample::default()
            },
        }
    }

    /// True when nothing varies: the constant mean wind alone.
    pub fn is_steady(&self) -> bool {
        self.turbulence.is_none() && self.gusts.is_empty() && self.shear.is_none()
    }

    /// The mean wind (m/s, NED) at `h_agl_m`, shear applied.
    pub(crate) fn mean_wind_ned(&self, h_agl_m: f64) -> Vector3<f64> {
        shear::mean_wind_ned(&self.mean_ref_ned, self.shear.as_ref(), h_agl_m)
    }

    /// The air at the aircraft at time `t_s`, after advancing the
    /// turbulence by `dt_s` (the time since the previous call: the control
    /// period; the first call may pass it too, the field starts
    /// stationary). `p_ned` is the CG position (height AGL = −z, the ground
    /// being z = 0), `v_ned` the aircraft's velocity over the ground (NED):
    /// the speed through the air mass, V = |v_ned − mean wind|, is computed
    /// here because the mean wind depends on the height.
    ///
    /// - Frozen-field speed: max(V, `turbulence_speed_floor_m_s`); the field
    ///   is marched V·dt through its scale lengths.
    /// - Hover rule: the u axis follows the horizontal part of v_ned − mean
    ///   wind when that is at least [`AXIS_MIN_SPEED_M_S`]; below it the
    ///   last axis is held. Before any axis was set it is north. The axis
    ///   turns at most [`AXIS_MAX_RATE_RAD_S`] (the first one is taken as
    ///   is). Hovering in a wind, V − mean = −wind: u lies along the wind.
    pub fn wind_ned(
        &mut self,
        t_s: f64,
        dt_s: f64,
        p_ned: &Vector3<f64>,
        v_ned: &Vector3<f64>,
    ) -> WindSample {
        let h = -p_ned.z;
        let mean_ned = self.mean_wind_ned(h);
        let turbulence_ned = match &mut self.turbulence {
            None => Vector3::zeros(),
            Some(turb) => {
                let rel = v_ned - mean_ned;
                let speed = rel.norm().max(turb.speed_floor_m_s);
                let horizontal = rel.x.hypot(rel.y);
                let axis = match (turb.axis_rad, horizontal >= AXIS_MIN_SPEED_M_S) {
                    (None, true) => rel.y.atan2(rel.x),
                    (None, false) => 0.0,
                    (Some(a), false) => a,
                    (Some(a), true) => {
                        let target = rel.y.atan2(rel.x);
                        let diff = (target - a + std::f64::consts::PI)
                            .rem_euclid(std::f64::consts::TAU)
                            - std::f64::consts::PI;
                        let max = AXIS_MAX_RATE_RAD_S * dt_s;
                        a + diff.clamp(-max, max)
                    }
                };
                turb.axis_rad = Some(axis);
                let scales = dryden_scales(h, turb.w20_m_s);
                let uvw = turb.filter.step(speed * dt_s, &scales, &mut turb.rng);
                if turb.axis_sin_cos.0 != axis {
                    let (s, c) = axis.sin_cos();
                    turb.axis_sin_cos = (axis, s, c);
                }
                let (_, s, c) = turb.axis_sin_cos;
                Vector3::new(uvw.x * c - uvw.y * s, uvw.x * s + uvw.y * c, uvw.z)
            }
        };
        self.last = WindSample {
            mean_ned,
            turbulence_ned,
            gust_ned: gust::gusts_ned(&self.gusts, t_s),
        };
        self.last
    }

    /// The sample of the last [`Atmosphere::wind_ned`] call (the mean wind at
    /// the reference height before the first).
    pub fn last(&self) -> WindSample {
        self.last
    }

    /// Azimuth (rad from north) of the turbulence u axis, `None` without
    /// turbulence or before the first call.
    pub fn turbulence_axis_rad(&self) -> Option<f64> {
        self.turbulence.as_ref().and_then(|t| t.axis_rad)
    }
}

/// Cost of [`Atmosphere::wind_ned`] (ns per call, best of `repeat` runs of
/// `calls` calls) with moderate turbulence, power-law shear and two gusts,
/// along a climbing, turning 15 m/s path at the 50 Hz control step — for
/// `vskye-viz bench`. Compare it with 20 physics steps: it is paid once per
/// control step.
pub fn wind_ned_ns_per_call(calls: u32, repeat: u32) -> f64 {
    let spec = WindSpec {
        velocity_ned: [2.0, 1.0, 0.0],
        turbulence: Some(TurbulenceLevel::Moderate),
        shear: Some(ShearSpec {
            law: ShearLaw::Power,
            exponent: None,
            roughness_length_m: None,
            reference_height_m: 10.0,
        }),
        gusts: vec![
            GustSpec {
                t_s: 1.0,
                duration_s: 3.0,
                velocity_ned: [0.0, 3.0, 0.0],
            },
            GustSpec {
                t_s: 2.0,
                duration_s: 1.0,
                velocity_ned: [1.0, 0.0, -1.0],
            },
        ],
        ..WindSpec::default()
    };
    let dt = 0.02;
    let mut best = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let mut atm = Atmosphere::new(&spec, 1);
        let t0 = std::time::Instant::now();
        let mut acc = Vector3::zeros();
        for k in 0..calls {
            let t = k as f64 * dt;
            let psi = 0.2 * t;
            let p = Vector3::new(0.0, 0.0, -(20.0 + (t % 100.0)));
            let v = Vector3::new(15.0 * psi.cos(), 15.0 * psi.sin(), -1.0);
            acc += atm
                .wind_ned(t % 5.0, dt, std::hint::black_box(&p), &v)
                .total_ned();
        }
        std::hint::black_box(acc);
        best = best.min(t0.elapsed().as_secs_f64());
    }
    best / f64::from(calls.max(1)) * 1e9
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn turbulent(level: TurbulenceLevel) -> WindSpec {
        WindSpec {
            turbulence: Some(level),
            ..WindSpec::default()
        }
    }

    #[test]
    fn steady_air_takes_todays_path() {
        let spec = WindSpec {
            velocity_ned: [1.0, 2.0, 0.0],
            ..WindSpec::default()
        };
        assert!(Atmosphere::from_spec(&spec, 7).is_none());
        let mut atm = Atmosphere::new(&spec, 7);
        assert!(atm.is_steady());
        let s = atm.wind_ned(3.0, 0.02, &Vector3::new(0.0, 0.0, -50.0), &Vector3::zeros());
        assert_eq!(s.total_ned(), Vector3::new(1.0, 2.0, 0.0));
        assert!(Atmosphere::from_spec(&turbulent(TurbulenceLevel::Light), 7).is_some());
    }

    #[test]
    fn parts_add_up_to_the_total() {
        let spec = WindSpec {
            velocity_ned: [2.0, 0.0, 0.0],
            turbulence: Some(TurbulenceLevel::Light),
            gusts: vec![GustSpec {
                t_s: 0.0,
                duration_s: 2.0,
                velocity_ned: [0.0, 4.0, 0.0],
            }],
            shear: Some(ShearSpec {
                law: ShearLaw::Power,
                exponent: Some(0.25),
                roughness_length_m: None,
                reference_height_m: 10.0,
            }),
            ..WindSpec::default()
        };
        let mut atm = Atmosphere::from_spec(&spec, 1).unwrap();
        let s = atm.wind_ned(
            1.0,
            0.02,
            &Vector3::new(0.0, 0.0, -160.0),
            &Vector3::zeros(),
        );
        assert!((s.mean_ned - Vector3::new(4.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((s.gust_ned - Vector3::new(0.0, 4.0, 0.0)).norm() < 1e-12);
        assert!(s.turbulence_ned.norm() > 0.0);
        assert_eq!(s.total_ned(), s.mean_ned + s.turbulence_ned + s.gust_ned);
        assert_eq!(atm.last(), s);
    }

    #[test]
    fn same_seed_same_air_other_seed_other_air() {
        let spec = turbulent(TurbulenceLevel::Moderate);
        let run = |seed: u64| -> Vec<Vector3<f64>> {
            let mut atm = Atmosphere::new(&spec, seed);
            (0..2000)
                .map(|k| {
                    let t = k as f64 * 0.02;
                    let p = Vector3::new(15.0 * t, 0.0, -(30.0 + 0.5 * t));
                    atm.wind_ned(t, 0.02, &p, &Vector3::new(15.0, 0.0, -0.5))
                        .total_ned()
                })
                .collect()
        };
        let (a, b, c) = (run(42), run(42), run(43));
        assert!(a
            .iter()
            .zip(&b)
            .all(|(x, y)| x.map(f64::to_bits) == y.map(f64::to_bits)));
        // Other seed: different from the first sample on, and uncorrelated.
        assert!(a.iter().zip(&c).all(|(x, y)| x != y));
        let mean_abs_diff: f64 =
            a.iter().zip(&c).map(|(x, y)| (x - y).norm()).sum::<f64>() / a.len() as f64;
        assert!(mean_abs_diff > 1.0, "{mean_abs_diff}");
        // The stream does not depend on other streams of the same seed.
        let mut own = ChaCha8Rng::seed_from_u64(42);
        own.set_stream(ATMOSPHERE_STREAM);
        let mut other = ChaCha8Rng::seed_from_u64(42);
        assert_ne!(
            rand::Rng::random::<u64>(&mut own),
            rand::Rng::random::<u64>(&mut other)
        );
    }

    #[test]
    fn u_axis_follows_the_airspeed_and_holds_in_hover() {
        let spec = turbulent(TurbulenceLevel::Light);
        let p = Vector3::new(0.0, 0.0, -50.0);
        let dt = 0.02;
        // Calm and at rest: north.
        let mut atm = Atmosphere::new(&spec, 5);
        atm.wind_ned(0.0, dt, &p, &Vector3::zeros());
        assert_eq!(atm.turbulence_axis_rad(), Some(0.0));
        // Flying east: the axis turns east at 1 rad/s and stays there.
        for k in 0..100 {
            atm.wind_ned(k as f64 * dt, dt, &p, &Vector3::new(0.0, 15.0, 0.0));
            if k == 49 {
                assert!((atm.turbulence_axis_rad().unwrap() - 1.0).abs() < 1e-12);
            }
        }
        let east = std::f64::consts::FRAC_PI_2;
        assert!((atm.turbulence_axis_rad().unwrap() - east).abs() < 1e-12);
        // Stopping (and creeping below 0.5 m/s): held.
        for _ in 0..100 {
            atm.wind_ned(0.0, dt, &p, &Vector3::new(-0.3, 0.2, 0.0));
        }
        assert!((atm.turbulence_axis_rad().unwrap() - east).abs() < 1e-12);

        // Flying north in calm air: u is north, so the NED north component
        // is σ_u-sized u and east is v; check the rotation against the
        // filter's own output on the same seed.
        let mut a = Atmosphere::new(&spec, 9);
        let s = a.wind_ned(0.0, dt, &p, &Vector3::new(15.0, 0.0, 0.0));
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        rng.set_stream(ATMOSPHERE_STREAM);
        let mut f = DrydenFilter::stationary(&mut rng);
        let uvw = f.step(
            15.0 * dt,
            &dryden_scales(50.0, spec.w20().unwrap()),
            &mut rng,
        );
        assert_eq!(s.turbulence_ned, uvw);
        // Flying west, first call: u is west (axis π), v north.
        let mut a = Atmosphere::new(&spec, 9);
        let s = a.wind_ned(0.0, dt, &p, &Vector3::new(0.0, -15.0, 0.0));
        assert!((s.turbulence_ned.y + uvw.x).abs() < 1e-12);
        assert!((s.turbulence_ned.x - uvw.y).abs() < 1e-12);
        assert_eq!(s.turbulence_ned.z, uvw.z);

        // Hovering in a 5 m/s wind blowing east: the air passes at 5 m/s,
        // the aircraft moves west relative to it: u is along the wind line.
        let windy = WindSpec {
            velocity_ned: [0.0, 5.0, 0.0],
            ..spec.clone()
        };
        let mut a = Atmosphere::new(&windy, 2);
        a.wind_ned(0.0, dt, &p, &Vector3::zeros());
        assert!((a.turbulence_axis_rad().unwrap().abs() - east).abs() < 1e-12);
    }

    #[test]
    fn frozen_speed_floor_keeps_hover_turbulence_alive() {
        let p = Vector3::new(0.0, 0.0, -20.0);
        let mut spec = turbulent(TurbulenceLevel::Moderate);
        let mut evolve = |floor: f64| {
            spec.turbulence_speed_floor_m_s = floor;
            let mut atm = Atmosphere::new(&spec, 11);
            let first = atm.wind_ned(0.0, 0.02, &p, &Vector3::zeros());
            let mut last = first;
            for k in 1..500 {
                last = atm.wind_ned(k as f64 * 0.02, 0.02, &p, &Vector3::zeros());
            }
            (first.turbulence_ned, last.turbulence_ned)
        };
        let (a, b) = evolve(0.0);
        assert_eq!(a, b, "no floor: the field is frozen in still-air hover");
        let (a, b) = evolve(1.0);
        assert!((a - b).norm() > 0.1, "floor 1 m/s: the field evolves");
    }
}
