//! The integrator's cost alone, for the `bench` subcommand: ns per RK4
//! step at a few flight conditions, so a change to the physics can be
//! measured apart from the controller and the mission logic.

use crate::atmosphere::{TurbulenceLevel, WindSpec};
use crate::dynamics::{FlatState, FlightModel};
use crate::frames::{q_nose_down, quat_from_euler, Euler};
use crate::mission::Mission;
use crate::params::Airframe;
use crate::rotors::Actuators;
use crate::sim::Simulation;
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

/// Simulated seconds per wall second of the headless flights of the bench
/// mission in calm air and in turbulence, measured back to back.
#[derive(Debug, Clone, PartialEq)]
pub struct TurbulenceCost {
    /// The bench mission with its turbulence, gusts and shear removed (its
    /// mean wind kept): × real time, best of the repeats.
    pub calm_x: f64,
    /// The same with the mission's turbulence, or moderate turbulence when
    /// it has none: × real time, best of the repeats.
    pub turbulent_x: f64,
    /// The turbulence flown (W20, m/s).
    pub w20_m_s: f64,
}

impl TurbulenceCost {
    /// Fraction of the calm speed lost to the turbulence.
    pub fn cost(&self) -> f64 {
        1.0 - self.turbulent_x / self.calm_x
    }
}

/// × real time of one headless flight of `m`, in wall time.
pub fn wall_speed(m: &Mission) -> Result<f64, String> {
    let mut sim = Simulation::new(m.clone())?;
    let t0 = std::time::Instant::now();
    while !sim.finished() {
        std::hint::black_box(sim.step());
    }
    let wall = t0.elapsed().as_secs_f64();
    Ok(sim.report(0.0).sim_time_s / wall)
}

/// Flies `m` in calm and in turbulent air, alternating, `repeat` times
/// each (the best of each: the machine's other load only ever slows a run
/// down, and alternating spreads a slow spell over both); `speed` flies
/// one and returns × real time (e.g. [`wall_speed`]).
pub fn turbulence_cost(
    m: &Mission,
    repeat: u32,
    mut speed: impl FnMut(&Mission) -> Result<f64, String>,
) -> Result<TurbulenceCost, String> {
    let mut calm = m.clone();
    calm.wind = WindSpec {
        velocity_ned: m.wind.velocity_ned,
        ..WindSpec::default()
    };
    let mut turbulent = m.clone();
    if turbulent.wind.w20().is_none() {
        turbulent.wind.turbulence = Some(TurbulenceLevel::Moderate);
        turbulent.wind.w20_m_s = None;
    }
    let w20_m_s = turbulent.wind.w20().unwrap_or_default();
    let (mut calm_x, mut turbulent_x) = (0.0f64, 0.0f64);
    for _ in 0..repeat.max(1) {
        calm_x = calm_x.max(speed(&calm)?);
        turbulent_x = turbulent_x.max(speed(&turbulent)?);
    }
    Ok(TurbulenceCost {
        calm_x,
        turbulent_x,
        w20_m_s,
    })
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

    #[test]
    fn turbulence_cost_flies_both_airs() {
        let src = "name = \"b\"\nduration = 1.0\n[initial]\nkind = \"hover\"\n\
                   position_ned = [0.0, 0.0, -50.0]\n[[phases]]\nkind = \"setpoints\"\n\
                   duration_s = 1.0\nsteps = [{ t_s = 0.0, position_ned = [0.0, 0.0, -50.0] }]\n";
        let m = Mission::from_toml(src, "b.toml", None).unwrap();
        let c = turbulence_cost(&m, 1, wall_speed).unwrap();
        assert!(c.calm_x > 0.0 && c.turbulent_x > 0.0, "{c:?}");
        assert!((c.w20_m_s - TurbulenceLevel::Moderate.w20_m_s()).abs() < 1e-12);
    }
}
