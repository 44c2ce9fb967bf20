//! The integrator's cost alone, for the `bench` subcommand: ns per RK4
//! step at a few flight conditions, so a change to the physics can be
//! measured apart from the controller and the mission logic.

use crate::dynamics::{FlatState, FlightModel};
use crate::frames::{q_nose_down, quat_from_euler, Euler};
use crate::params::Airframe;
use crate::rotors::Actuators;
use nalgebra::{UnitQuaternion, Vector3};

/// One measured condition.
#[derive(Debug, Clone, PartialEq)]
pub struct KernelFigure {
    pub condition: &'static str,
    pub ns_per_step: f64,
}

/// Steps between restarts from the initial state, so each condition stays
/// in its flight regime for the whole measurement.
const RESTART_EVERY: u32 = 500;

/// Times `steps` RK4 steps of `dt` (best of `repeat`) in still air at:
/// hover drifting sideways (post-stall α, the cubic branch), hover climbing
/// (air from behind the nose-down wing, α ≈ 180°: the mirrored sine branch),
/// wing-borne cruise (pre-stall α, the sine branch) and at rest (no air
/// load: the rigid-body arithmetic alone).
pub fn kernel_figures(af: &Airframe, dt: f64, steps: u32, repeat: u32) -> Vec<KernelFigure> {
    let hover = Actuators::hover(af);
    let level = quat_from_euler(Euler {
        roll: 0.0,
        pitch: 0.05,
        yaw: 0.3,
    });
    let conditions: [(&'static str, UnitQuaternion<f64>, [f64; 3]); 4] = [
        ("hover, drifting sideways", q_nose_down(), [0.1, 0.2, 2.0]),
        ("hover, climbing", q_nose_down(), [-1.5, 0.1, 0.2]),
        ("cruise at 15 m/s", level, [15.0, 0.1, 0.8]),
        ("at rest (no air load)", q_nose_down(), [0.0, 0.0, 0.0]),
    ];
    let model = FlightModel::new(af, &hover, &Vector3::zeros());
    conditions
        .iter()
        .map(|&(condition, q, v)| {
            let q = q.into_inner();
            let x0: FlatState = [
                0.0, 0.0, -200.0, v[0], v[1], v[2], q.w, q.i, q.j, q.k, 0.02, -0.01, 0.01,
            ];
            let mut best = f64::INFINITY;
            for _ in 0..repeat.max(1) {
                let t0 = std::time::Instant::now();
                for _ in 0..steps / RESTART_EVERY {
                    let (x, n) =
                        model.steps_above_ground(std::hint::black_box(&x0), dt, RESTART_EVERY);
                    std::hint::black_box((x, n));
                }
                best = best.min(t0.elapsed().as_secs_f64());
            }
            KernelFigure {
                condition,
                ns_per_step: best / (steps / RESTART_EVERY * RESTART_EVERY).max(1) as f64 * 1e9,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_condition_is_measured() {
        let figures = kernel_figures(&Airframe::default(), 1e-3, 2 * RESTART_EVERY, 1);
        assert_eq!(figures.len(), 4);
        assert!(figures
            .iter()
            .all(|f| f.ns_per_step.is_finite() && f.ns_per_step > 0.0));
    }
}
