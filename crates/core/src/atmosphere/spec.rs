//! The mission-facing description of the air, `[wind]` in a mission file.
//!
//! Today's files (`[wind] velocity_ned = [..]`, or no `[wind]` at all)
//! parse unchanged and describe calm or steady air; every other key is
//! opt-in. [`WindSpec::validate`] returns every problem at once, each with
//! its dotted path relative to `wind` (`gusts[1].duration_s`), so the
//! mission loader can locate them in the file.

use crate::problem::{join, Problems, Validate};
use serde::{Deserialize, Serialize};

/// Knots to m/s (exact by definition of the knot).
pub const KT_TO_M_S: f64 = 1852.0 / 3600.0;

/// Default floor of the frozen-turbulence speed (m/s): see
/// [`WindSpec::turbulence_speed_floor_m_s`].
pub const DEFAULT_SPEED_FLOOR_M_S: f64 = 1.0;

/// `[wind]`: mean wind, optional shear, Dryden turbulence and 1-cosine gusts.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Mean wind (m/s, NED, the direction the air moves *to*) at the shear
    /// reference height; at every height when there is no shear.
    #[serde(default)]
    pub velocity_ned: [f64; 3],
    /// Turbulence by name (MIL-F-8785C W20 = 15, 30, 45 kt).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<TurbulenceLevel>,
    /// Turbulence by the wind speed at 20 ft AGL, W20 (m/s): σ_w = 0.1 W20.
    /// Independent of `velocity_ned`: give the W20 that matches the mean
    /// wind if the two should agree.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w20_m_s: Option<f64>,
    /// Lowest speed (m/s) at which the aircraft is taken to move through the
    /// frozen turbulence field. Hovering in calm air the speed through the
    /// air mass is ≈ 0 and Taylor's hypothesis would freeze the field into
    /// a constant random wind; real eddies still evolve, on a time scale of
    /// the order L/1 m/s. 0 restores the pure frozen field.
    #[serde(default = "default_floor")]
    pub turbulence_speed_floor_m_s: f64,
    /// Discrete 1-cosine gusts; overlapping gusts add.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gusts: Vec<GustSpec>,
    /// Wind shear near the ground; none (the same mean wind at every
    /// height) unless given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear: Option<ShearSpec>,
}

fn default_floor() -> f64 {
    DEFAULT_SPEED_FLOOR_M_S
}

impl Default for WindSpec {
    fn default() -> Self {
        WindSpec {
            velocity_ned: [0.0; 3],
            turbulence: None,
            w20_m_s: None,
            turbulence_speed_floor_m_s: DEFAULT_SPEED_FLOOR_M_S,
            gusts: Vec::new(),
            shear: None,
        }
    }
}

/// Named turbulence intensities of MIL-F-8785C (low altitude: Fig. 10's
/// W20; above 2000 ft: the 1e-2, 1e-3, 1e-5 exceedance curves of Fig. 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TurbulenceLevel {
    /// W20 15 kt; 1e-2 exceedance above 2000 ft.
    Light,
    /// W20 30 kt; 1e-3 exceedance above 2000 ft.
    Moderate,
    /// W20 45 kt; 1e-5 exceedance above 2000 ft.
    Severe,
}

impl TurbulenceLevel {
    /// W20 (m/s): 15, 30, 45 kt.
    pub fn w20_m_s(self) -> f64 {
        let kt = match self {
            TurbulenceLevel::Light => 15.0,
            TurbulenceLevel::Moderate => 30.0,
            TurbulenceLevel::Severe => 45.0,
        };
        kt * KT_TO_M_S
    }

    /// The name in the mission file (`light`, `moderate`, `severe`).
    pub fn name(self) -> &'static str {
        match self {
            TurbulenceLevel::Light => "light",
            TurbulenceLevel::Moderate => "moderate",
            TurbulenceLevel::Severe => "severe",
        }
    }
}

/// `[[wind.gusts]]`: v(t) = ½ v_peak (1 − cos(2π (t − t_s)/duration_s)) for
/// t_s ≤ t ≤ t_s + duration_s, zero outside.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GustSpec {
    /// Start (s of simulated time).
    pub t_s: f64,
    /// Length of the whole bump (s), > 0; the peak is at its middle.
    pub duration_s: f64,
    /// Peak velocity (m/s, NED) added to the air.
    pub velocity_ned: [f64; 3],
}

/// Which wind-shear profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ShearLaw {
    /// W(h) = W_ref (h / h_ref)^exponent.
    Power,
    /// W(h) = W_ref ln(h / z0) / ln(h_ref / z0) (MIL-F-8785C 3.7.3.3).
    Log,
}

/// `shear = { law = "power", exponent = 0.143, reference_height_m = 10.0 }`
/// or `shear = { law = "log", roughness_length_m = 0.0457 }`. Scales the
/// horizontal part of `velocity_ned` with height AGL; its vertical part is
/// kept. Below the profile's zero (ground for the power law, z0 for the
/// log law) the mean wind is zero.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ShearSpec {
    /// Which profile (`power` or `log`).
    pub law: ShearLaw,
    /// Power-law exponent (power law only): default 1/7, the classic
    /// neutral-stability value over open terrain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
    /// Roughness length z0 (m, log law only): default 0.15 ft = 0.0457 m,
    /// MIL-F-8785C's value for the terminal flight phases (category C).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roughness_length_m: Option<f64>,
    /// Height AGL (m) at which `velocity_ned` holds: default 10 m, the
    /// meteorological anemometer height (6.096 m is the standard's 20 ft).
    #[serde(default = "default_reference_height")]
    pub reference_height_m: f64,
}

/// Default power-law exponent.
pub const DEFAULT_SHEAR_EXPONENT: f64 = 1.0 / 7.0;
/// Default log-law roughness length (m): 0.15 ft.
pub const DEFAULT_ROUGHNESS_LENGTH_M: f64 = 0.15 * 0.3048;
/// Default shear reference height (m).
pub const DEFAULT_REFERENCE_HEIGHT_M: f64 = 10.0;

fn default_reference_height() -> f64 {
    DEFAULT_REFERENCE_HEIGHT_M
}

impl WindSpec {
    /// W20 (m/s) of the turbulence, `None` when there is none.
    pub fn w20(&self) -> Option<f64> {
        match (self.turbulence, self.w20_m_s) {
            (Some(level), _) => Some(level.w20_m_s()),
            (None, Some(w)) if w > 0.0 => Some(w),
            _ => None,
        }
    }

    /// True when the air is exactly today's: a constant mean wind (possibly
    /// zero), no turbulence, no gusts, no shear.
    pub fn is_steady(&self) -> bool {
        self.w20().is_none() && self.gusts.is_empty() && self.shear.is_none()
    }

    /// One paragraph on the air, for `vskye-viz check` and the recording's
    /// mission text.
    pub fn describe(&self) -> String {
        let [n, e, d] = self.velocity_ned;
        let horizontal = n.hypot(e);
        let mut s = if horizontal == 0.0 && d == 0.0 {
            "Calm mean air".to_string()
        } else {
            // Meteorological convention: the direction the wind comes from.
            let from_deg = (e.atan2(n).to_degrees() + 180.0).rem_euclid(360.0);
            let mut s = format!(
                "Mean wind {horizontal:.1} m/s from {from_deg:.0}° (NED [{n}, {e}, {d}] m/s)"
            );
            if let Some(sh) = &self.shear {
                s.push_str(&format!(" at {} m AGL", sh.reference_height_m));
            }
            s
        };
        match &self.shear {
            None => s.push_str(", the same at every height"),
            Some(sh) => match sh.law {
                ShearLaw::Power => s.push_str(&format!(
                    ", sheared by the power law (h/{} m)^{:.3}",
                    sh.reference_height_m,
                    sh.exponent.unwrap_or(DEFAULT_SHEAR_EXPONENT)
                )),
                ShearLaw::Log => s.push_str(&format!(
                    ", sheared by the log profile ln(h/z0)/ln({} m/z0), z0 = {} m",
                    sh.reference_height_m,
                    sh.roughness_length_m.unwrap_or(DEFAULT_ROUGHNESS_LENGTH_M)
                )),
            },
        }
        s.push_str(". ");
        match self.w20() {
            None => s.push_str("No turbulence"),
            Some(w20) => {
                let name = self
                    .turbulence
                    .map(|l| format!("{} ", l.name()))
                    .unwrap_or_default();
                s.push_str(&format!(
                    "{name}Dryden turbulence (MIL-F-8785C), W20 = {w20:.1} m/s ({:.0} kt): \
                     σ_w = {:.2} m/s below 1000 ft, frozen-field speed ≥ {} m/s",
                    w20 / KT_TO_M_S,
                    0.1 * w20,
                    self.turbulence_speed_floor_m_s
                ));
            }
        }
        s.push_str(". ");
        if self.gusts.is_empty() {
            s.push_str("No gusts.");
        } else {
            s.push_str(&format!("{} 1-cosine gust(s):", self.gusts.len()));
            for g in &self.gusts {
                let [gn, ge, gd] = g.velocity_ned;
                s.push_str(&format!(
                    " [{gn}, {ge}, {gd}] m/s peak from t = {} s for {} s;",
                    g.t_s, g.duration_s
                ));
            }
            s.pop();
            s.push('.');
        }
        s
    }
}

impl Validate for WindSpec {
    /// Every problem, in file order; empty when the spec is usable.
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::require!(
            out,
            path,
            self.velocity_ned,
            |v| v.iter().all(|c| c.is_finite()),
            "must be three finite numbers (m/s, NED)"
        );
        if let Some(w) = self.w20_m_s {
            let at = join(path, "w20_m_s");
            if self.turbulence.is_some() {
                out.push(
                    &at,
                    "give either `turbulence` (a level) or `w20_m_s`, not both",
                );
            }
            if !w.is_finite() || w < 0.0 {
                out.push(at, format!("must be a finite speed ≥ 0 m/s, got {w}"));
            }
        }
        crate::require!(
            out,
            path,
            self.turbulence_speed_floor_m_s,
            |v| v.is_finite() && v >= 0.0,
            "must be a finite speed ≥ 0 m/s, got {v}"
        );
        if let Some(s) = &self.shear {
            let href = s.reference_height_m;
            crate::require!(
                out,
                &join(path, "shear"),
                s.reference_height_m,
                |v| v.is_finite() && v > 0.0,
                "must be a finite height > 0 m, got {v}"
            );
            let mut bad = |at: &str, msg: &str| out.push(join(path, at), msg);
            match s.law {
                ShearLaw::Power => {
                    if s.roughness_length_m.is_some() {
                        bad(
                            "shear.roughness_length_m",
                            "belongs to law = \"log\"; the power law takes `exponent`",
                        );
                    }
                    if let Some(e) = s.exponent {
                        if !e.is_finite() || !(0.0..=1.0).contains(&e) {
                            bad(
                                "shear.exponent",
                                &format!("must be between 0 and 1, got {e}"),
                            );
                        }
                    }
                }
                ShearLaw::Log => {
                    if s.exponent.is_some() {
                        bad(
                            "shear.exponent",
                            "belongs to law = \"power\"; the log law takes `roughness_length_m`",
                        );
                    }
                    let z0 = s.roughness_length_m.unwrap_or(DEFAULT_ROUGHNESS_LENGTH_M);
                    if !z0.is_finite() || z0 <= 0.0 {
                        bad(
                            "shear.roughness_length_m",
                            &format!("must be a finite length > 0 m, got {z0}"),
                        );
                    } else if href.is_finite() && href <= z0 {
                        bad(
                            "shear.reference_height_m",
                            &format!("must be above the roughness length {z0} m, got {href}"),
                        );
                    }
                }
            }
        }
        for (i, g) in self.gusts.iter().enumerate() {
            let at = join(path, &format!("gusts[{i}]"));
            crate::require!(
                out,
                &at,
                g.t_s,
                |v| v.is_finite(),
                "must be a finite time (s)"
            );
            crate::require!(
                out,
                &at,
                g.duration_s,
                |v| v.is_finite() && v > 0.0,
                "must be a finite duration > 0 s, got {v}"
            );
            crate::require!(
                out,
                &at,
                g.velocity_ned,
                |v| v.iter().all(|c| c.is_finite()),
                "must be three finite numbers (m/s, NED)"
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(src: &str) -> Result<WindSpec, toml::de::Error> {
        toml::from_str(src)
    }

    #[test]
    fn todays_wind_tables_parse_as_steady_air() {
        let w = parse("velocity_ned = [0.8, 1.8, 0.0]").unwrap();
        assert_eq!(w.velocity_ned, [0.8, 1.8, 0.0]);
        assert!(w.is_steady());
        assert!(w.problems("").is_empty());
        assert_eq!(parse("").unwrap(), WindSpec::default());
        assert!(WindSpec::default().is_steady());
    }

    #[test]
    fn full_table_parses() {
        let w = parse(
            r#"
            velocity_ned = [3.0, 0.0, 0.0]
            turbulence = "moderate"
            shear = { law = "power", exponent = 0.2, reference_height_m = 6.096 }
            [[gusts]]
            t_s = 10.0
            duration_s = 2.0
            velocity_ned = [0.0, 4.0, 0.0]
            "#,
        )
        .unwrap();
        assert_eq!(w.turbulence, Some(TurbulenceLevel::Moderate));
        assert!((w.w20().unwrap() - 15.433).abs() < 1e-3);
        assert_eq!(w.gusts.len(), 1);
        assert_eq!(w.shear.as_ref().unwrap().exponent, Some(0.2));
        assert!(w.problems("").is_empty(), "{:?}", w.problems(""));
        assert!(!w.is_steady());
        let text = w.describe();
        for word in [
            "moderate",
            "W20 = 15.4",
            "power law",
            "1 1-cosine gust",
            "from 180°",
        ] {
            assert!(text.contains(word), "{word} not in: {text}");
        }
    }

    #[test]
    fn unknown_keys_and_levels_are_refused() {
        assert!(parse("velocity = [1.0, 0.0, 0.0]").is_err());
        let e = parse(r#"turbulence = "extreme""#).unwrap_err().to_string();
        assert!(e.contains("extreme") && e.contains("moderate"), "{e}");
        assert!(parse("shear = { law = \"cubic\" }").is_err());
        assert!(parse("shear = { law = \"power\", height = 3.0 }").is_err());
        assert!(parse(
            "[[gusts]]\nt_s = 1.0\nduration_s = 1.0\nvelocity_ned = [0.0, 0.0, 0.0]\nshape = 1"
        )
        .is_err());
    }

    #[test]
    fn every_bad_value_names_its_field() {
        let w = WindSpec {
            velocity_ned: [f64::NAN, 0.0, 0.0],
            turbulence: Some(TurbulenceLevel::Light),
            w20_m_s: Some(-3.0),
            turbulence_speed_floor_m_s: -1.0,
            gusts: vec![
                GustSpec {
                    t_s: 1.0,
                    duration_s: 2.0,
                    velocity_ned: [1.0, 0.0, 0.0],
                },
                GustSpec {
                    t_s: f64::INFINITY,
                    duration_s: 0.0,
                    velocity_ned: [0.0, f64::NAN, 0.0],
                },
                GustSpec {
                    t_s: 0.0,
                    duration_s: -1.0,
                    velocity_ned: [0.0, 0.0, 0.0],
                },
            ],
            shear: Some(ShearSpec {
                law: ShearLaw::Power,
                exponent: Some(1.5),
                roughness_length_m: Some(0.1),
                reference_height_m: 0.0,
            }),
        };
        let paths: Vec<String> = w.problems("").into_iter().map(|p| p.path).collect();
        assert_eq!(
            paths,
            [
                "velocity_ned",
                "w20_m_s",
                "w20_m_s",
                "turbulence_speed_floor_m_s",
                "shear.reference_height_m",
                "shear.roughness_length_m",
                "shear.exponent",
                "gusts[1].t_s",
                "gusts[1].duration_s",
                "gusts[1].velocity_ned",
                "gusts[2].duration_s",
            ]
        );
        let log = WindSpec {
            shear: Some(ShearSpec {
                law: ShearLaw::Log,
                exponent: Some(0.1),
                roughness_length_m: Some(2.0),
                reference_height_m: 1.0,
            }),
            ..WindSpec::default()
        };
        let paths: Vec<String> = log.problems("").into_iter().map(|p| p.path).collect();
        assert_eq!(paths, ["shear.exponent", "shear.reference_height_m"]);
        let neg_z0 = WindSpec {
            shear: Some(ShearSpec {
                law: ShearLaw::Log,
                exponent: None,
                roughness_length_m: Some(-0.1),
                reference_height_m: 10.0,
            }),
            ..WindSpec::default()
        };
        assert_eq!(neg_z0.problems("")[0].path, "shear.roughness_length_m");
    }

    #[test]
    fn w20_zero_means_no_turbulence() {
        let w = parse("w20_m_s = 0.0").unwrap();
        assert!(w.problems("").is_empty());
        assert_eq!(w.w20(), None);
        assert!(w.is_steady());
    }
}
