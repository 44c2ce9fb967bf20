//! Virtual inputs (paper eqs. 65-68) and their inverse, the mixer.
//!
//! ```text
//! u1 = ½(δ_L − δ_R)   u2 = −(λ_R + λ_L)   u3 = λ_R − λ_L   u4 = ½(δ_R + δ_L)
//! ```
//! In hover u1 drives ψ_v (ṙ), u2 drives θ_v (q̇), u3 the heading rate (ṗ)
//! and u4 the vertical acceleration (positive u4 is *less* lift).

use crate::rotors::Actuators;

/// The four virtual inputs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Virtual {
    /// Differential throttle ½(δ_L − δ_R).
    pub u1: f64,
    /// Collective tilt −(λ_R + λ_L) (rad).
    pub u2: f64,
    /// Differential tilt λ_R − λ_L (rad).
    pub u3: f64,
    /// Collective throttle ½(δ_R + δ_L).
    pub u4: f64,
}

/// Virtual inputs → actuators.
pub fn mix(u: &Virtual) -> Actuators {
    Actuators {
        delta_r: u.u4 - u.u1,
        delta_l: u.u4 + u.u1,
        lambda_r: (u.u3 - u.u2) / 2.0,
        lambda_l: -(u.u3 + u.u2) / 2.0,
    }
}

/// Actuators → virtual inputs.
pub(crate) fn unmix(a: &Actuators) -> Virtual {
    Virtual {
        u1: 0.5 * (a.delta_l - a.delta_r),
        u2: -(a.lambda_r + a.lambda_l),
        u3: a.lambda_r - a.lambda_l,
        u4: 0.5 * (a.delta_r + a.delta_l),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixer_and_inverse_round_trip() {
        let u = Virtual {
            u1: 0.1,
            u2: -0.3,
            u3: 0.25,
            u4: -0.37,
        };
        let back = unmix(&mix(&u));
        assert!((back.u1 - u.u1).abs() < 1e-15);
        assert!((back.u2 - u.u2).abs() < 1e-15);
        assert!((back.u3 - u.u3).abs() < 1e-15);
        assert!((back.u4 - u.u4).abs() < 1e-15);
        let a = Actuators {
            delta_r: 0.3,
            delta_l: -0.2,
            lambda_r: 0.1,
            lambda_l: 0.4,
        };
        let a2 = mix(&unmix(&a));
        assert!((a2.delta_r - a.delta_r).abs() < 1e-15 && (a2.lambda_l - a.lambda_l).abs() < 1e-15);
    }
}
