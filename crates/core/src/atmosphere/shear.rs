//! The mean wind against height: a power law or the log profile scales the
//! horizontal part of the mean wind given at a reference height.

use super::spec::{ShearLaw, ShearSpec, DEFAULT_ROUGHNESS_LENGTH_M, DEFAULT_SHEAR_EXPONENT};
use nalgebra::Vector3;

/// A resolved shear profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shear {
    /// W(h) = W_ref (h/h_ref)^exponent, zero at and below the ground.
    Power {
        /// The power law's exponent.
        exponent: f64,
        /// Height the mean wind is given at (m AGL).
        reference_height_m: f64,
    },
    /// W(h) = W_ref ln(h/z0)/ln(h_ref/z0), zero at and below z0.
    Log {
        /// Surface roughness length z0 (m).
        roughness_length_m: f64,
        /// Height the mean wind is given at (m AGL).
        reference_height_m: f64,
    },
}

impl Shear {
    /// From a validated spec (defaults filled in).
    pub fn from_spec(s: &ShearSpec) -> Self {
        match s.law {
            ShearLaw::Power => Shear::Power {
                exponent: s.exponent.unwrap_or(DEFAULT_SHEAR_EXPONENT),
                reference_height_m: s.reference_height_m,
            },
            ShearLaw::Log => Shear::Log {
                roughness_length_m: s.roughness_length_m.unwrap_or(DEFAULT_ROUGHNESS_LENGTH_M),
                reference_height_m: s.reference_height_m,
            },
        }
    }

    /// W(h)/W(h_ref) at height `h_agl_m`.
    pub fn factor(&self, h_agl_m: f64) -> f64 {
        match *self {
            Shear::Power {
                exponent,
                reference_height_m,
            } => {
                if h_agl_m <= 0.0 {
                    0.0
                } else {
                    (h_agl_m / reference_height_m).powf(exponent)
                }
            }
            Shear::Log {
                roughness_length_m: z0,
                reference_height_m,
            } => {
                if h_agl_m <= z0 {
                    0.0
                } else {
                    (h_agl_m / z0).ln() / (reference_height_m / z0).ln()
                }
            }
        }
    }
}

/// The mean wind (m/s, NED) at `h_agl_m`: `mean_ref_ned` with its
/// horizontal part scaled by the profile (its vertical part kept).
pub fn mean_wind_ned(
    mean_ref_ned: &Vector3<f64>,
    shear: Option<&Shear>,
    h_agl_m: f64,
) -> Vector3<f64> {
    match shear {
        None => *mean_ref_ned,
        Some(s) => {
            let f = s.factor(h_agl_m);
            Vector3::new(mean_ref_ned.x * f, mean_ref_ned.y * f, mean_ref_ned.z)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_law_values() {
        let s = Shear::Power {
            exponent: 1.0 / 7.0,
            reference_height_m: 10.0,
        };
        let w = Vector3::new(3.0, -4.0, 0.5);
        assert_eq!(mean_wind_ned(&w, Some(&s), 10.0), w);
        // (100/10)^(1/7) = 1.389495...
        let w100 = mean_wind_ned(&w, Some(&s), 100.0);
        assert!((w100.x - 3.0 * 1.389_495_494_373_136).abs() < 1e-12);
        assert!((w100.y + 4.0 * 1.389_495_494_373_136).abs() < 1e-12);
        assert_eq!(w100.z, 0.5);
        assert!((s.factor(2.5) - 0.25f64.powf(1.0 / 7.0)).abs() < 1e-15);
        assert_eq!(s.factor(0.0), 0.0);
        assert_eq!(s.factor(-1.0), 0.0);
        assert_eq!(mean_wind_ned(&w, None, 250.0), w);
    }

    #[test]
    fn log_profile_values() {
        // The notes' MIL-F-8785C figures: W20 reference (20 ft), z0 = 0.15
        // ft: u/W20 = 1.10, 1.43, 1.57, 1.80 at 10, 50, 100, 300 m; z0 = 2
        // ft: 1.22, 1.91, 2.22, 2.69.
        for (z0_ft, expect) in [
            (0.15, [1.10, 1.43, 1.57, 1.80]),
            (2.0, [1.22, 1.91, 2.22, 2.69]),
        ] {
            let s = Shear::Log {
                roughness_length_m: z0_ft * 0.3048,
                reference_height_m: 20.0 * 0.3048,
            };
            for (h, e) in [10.0, 50.0, 100.0, 300.0].iter().zip(expect) {
                assert!(
                    (s.factor(*h) - e).abs() < 0.006,
                    "z0 {z0_ft} ft, {h} m: {}",
                    s.factor(*h)
                );
            }
            assert!((s.factor(20.0 * 0.3048) - 1.0).abs() < 1e-15);
            assert_eq!(s.factor(z0_ft * 0.3048), 0.0);
            assert_eq!(s.factor(0.0), 0.0);
        }
    }
}
