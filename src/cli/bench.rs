//! `vskye-viz bench`: simulated seconds per wall second of the whole
//! flight, then the integrator's cost alone (ns per RK4 step at a few
//! flight conditions, so a change to the physics can be measured apart
//! from the controller and the mission logic), the sensors' and the
//! turbulence's cost.

use anyhow::Result;
use nalgebra::{UnitQuaternion, Vector3};
use std::path::Path;
use vskye_core::atmosphere::{TurbulenceLevel, WindSpec};
use vskye_core::dynamics::{FlatState, FlightModel};
use vskye_core::frames::{q_nose_down, quat_from_euler, Euler};
use vskye_core::mission::Mission;
use vskye_core::params::Airframe;
use vskye_core::rotors::Actuators;
use vskye_core::sim::Simulation;

/// What `bench` flies by default: the authors' step schedule.
const BENCH_MISSION: &str = include_str!("../../missions/vtol-steps.toml");

/// `vskye-viz bench [MISSION] --repeat N`: prints the figures; the exit status.
pub fn main(mission: Option<&Path>, repeat: u32) -> Result<i32> {
    let m = match mission {
        Some(p) => super::load_mission(Some(p), None, None)?,
        None => Mission::from_toml(BENCH_MISSION, "built-in:missions/vtol-steps.toml", None)?,
    };
    let (best, sim_s) = bench_flight(&m, repeat)?;
    let steps = sim_s / m.timing.physics_dt_s;
    outln!("mission: {}", m.source);
    outln!("simulated {sim_s:.2} s at {} ms physics ({} RK4 steps), best of {repeat}: {best:.4} s wall", m.timing.physics_dt_s * 1e3, steps as u64);
    outln!(
        "speed: {:.0}× real time, {:.0} ns per physics step (incl. control)",
        sim_s / best,
        best / steps * 1e9
    );
    outln!("RK4 step alone (no controller), thread CPU time, best of {repeat}:");
    for f in kernel_figures(&m.airframe, m.timing.physics_dt_s, 200_000, repeat) {
        outln!("  {:<26} {:6.1} ns", f.condition, f.ns_per_step);
    }
    print_sensing_cost(&m, repeat)?;
    print_turbulence_cost(&m, repeat)?;
    Ok(0)
}

/// The mission on sensors and the estimator (issue 10: at most 25 % of
/// the speed), back to back with the flight without them, each best of
/// `repeat`: the sensing alone (sensors and estimator beside the same
/// flight on the truth) and flying on it (a different flight: noise keeps
/// the air moving).
fn print_sensing_cost(m: &Mission, repeat: u32) -> Result<()> {
    let mut on = m.clone();
    on.sensors.enabled = true;
    let mut off = m.clone();
    off.sensors.enabled = false;
    // Interleaved, so that a busy moment of a shared machine
    // hits the three alike; best of `repeat` each.
    let mut best = [(f64::INFINITY, 0.0); 3];
    for _ in 0..repeat.max(1) {
        for (i, (mission, observe)) in [(&off, false), (&on, true), (&on, false)]
            .into_iter()
            .enumerate()
        {
            let (wall, sim) = bench_flight_with(mission, 1, observe, true)?;
            if wall < best[i].0 {
                best[i] = (wall, sim);
            }
        }
    }
    let [(off_best, off_sim_s), (obs_best, obs_sim_s), (on_best, on_sim_s)] = best;
    let speed = |sim: f64, wall: f64| sim / wall;
    let off_speed = speed(off_sim_s, off_best);
    outln!(
        "sensors and estimator ({}), back to back, thread CPU time; without: {:.0}× real time",
        if m.sensors.enabled {
            "as the mission sets them"
        } else {
            "defaults switched on"
        },
        off_speed,
    );
    for (what, sp) in [
        (
            "running beside the same flight (the sensing alone)",
            speed(obs_sim_s, obs_best),
        ),
        (
            "flown on (controllers on the estimate)",
            speed(on_sim_s, on_best),
        ),
    ] {
        outln!(
            "  {what}: {sp:.0}× real time, {:.1} % slower",
            100.0 * (1.0 - sp / off_speed)
        );
    }
    if let Some(breeze) = in_moving_air(m) {
        // Still air lets a hover on the truth skip the aerodynamics (below
        // 0.1 m/s of airspeed it is exactly zero); on estimates the noise
        // keeps the aircraft moving, so that flight pays it. In a steady
        // breeze both pay it, and what is left is the sensing's own cost.
        let (mut off_b, mut on_b) = ((f64::INFINITY, 0.0), (f64::INFINITY, 0.0));
        let mut on_breeze = breeze.clone();
        on_breeze.sensors.enabled = true;
        let mut off_breeze = breeze;
        off_breeze.sensors.enabled = false;
        for _ in 0..repeat.max(1) {
            for (best, mission) in [(&mut off_b, &off_breeze), (&mut on_b, &on_breeze)] {
                let (wall, sim) = bench_flight_with(mission, 1, false, true)?;
                if wall < best.0 {
                    *best = (wall, sim);
                }
            }
        }
        let (off_x, on_x) = (speed(off_b.1, off_b.0), speed(on_b.1, on_b.0));
        outln!(
            "  flown on, both in a steady {BREEZE_M_S} m/s wind (the aerodynamics evaluated in both): {on_x:.0}× vs {off_x:.0}× real time, {:.1} % slower",
            100.0 * (1.0 - on_x / off_x)
        );
    }
    outln!(
        "  sensors + estimator alone: {:.0} ns per control period",
        vskye_core::estimator::control_period_cost_ns(
            &on.sensors,
            &on.estimator,
            m.timing.physics_dt_s,
            m.timing.control_period_s,
            2000,
            repeat,
        )
    );
    Ok(())
}

/// The steady wind (m/s, north) in which `bench` also compares a
/// still-air mission's flights: about the turbulence's own σ, so that the
/// comparison is between two flights whose air loads are both evaluated.
const BREEZE_M_S: f64 = 2.0;

/// `m` in a steady [`BREEZE_M_S`] wind when it flies in still air (`None`
/// when its air already moves).
fn in_moving_air(m: &Mission) -> Option<Mission> {
    let still = m.wind.velocity_ned == [0.0; 3] && m.wind.is_steady();
    still.then(|| {
        let mut b = m.clone();
        b.wind.velocity_ned = [BREEZE_M_S, 0.0, 0.0];
        b.wind_ned = Vector3::new(BREEZE_M_S, 0.0, 0.0);
        b
    })
}

/// `bench`: what turbulence costs, per control step and on the flight.
fn print_turbulence_cost(m: &Mission, repeat: u32) -> Result<()> {
    let ns = vskye_core::atmosphere::wind_ned_ns_per_call(100_000, repeat);
    outln!("atmosphere (moderate turbulence, shear, 2 gusts): {ns:.1} ns per wind_ned call, once per control step");
    // Thread CPU time, like the sensing figures: a busy shared machine
    // then slows both flights alike.
    let c = turbulence_cost(m, repeat, |m| {
        let (spent, sim_s) = bench_flight_with(m, 1, false, true)?;
        Ok(sim_s / spent)
    })?;
    outln!(
        "turbulence on (W20 {:.1} m/s) vs off, back to back, thread CPU time, best of {repeat}: {:.0}× vs {:.0}× real time, {:+.1} % speed",
        c.w20_m_s,
        c.turbulent_x,
        c.calm_x,
        -100.0 * c.cost()
    );
    if let Some(breeze) = in_moving_air(m) {
        let c = turbulence_cost(&breeze, repeat, |m| {
            let (spent, sim_s) = bench_flight_with(m, 1, false, true)?;
            Ok(sim_s / spent)
        })?;
        outln!(
            "  over a steady {BREEZE_M_S} m/s wind vs that wind alone (the aerodynamics evaluated in both): {:.0}× vs {:.0}× real time, {:+.1} % speed",
            c.turbulent_x,
            c.calm_x,
            -100.0 * c.cost()
        );
    }
    Ok(())
}

/// CPU time of the calling thread (s): `clock_gettime(CLOCK_THREAD_CPUTIME_ID)`
/// on Linux (`None` elsewhere). Not `/proc/thread-self/schedstat`: that
/// only advances at scheduler ticks (steps of up to 4 ms on a VM), which
/// is ±15-25 % of a 15-35 ms flight; this clock is exact to ~1 µs.
#[cfg(target_os = "linux")]
fn thread_cpu_s() -> Option<f64> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable `timespec` for the call to fill.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
}

#[cfg(not(target_os = "linux"))]
fn thread_cpu_s() -> Option<f64> {
    None
}

/// Flies `m` headless `repeat` times: (best wall s, simulated s). With
/// `observe_only` the sensors and estimator run beside a flight on the
/// true state.
fn bench_flight(m: &Mission, repeat: u32) -> Result<(f64, f64)> {
    bench_flight_with(m, repeat, false, false)
}

/// As `bench_flight`; with `cpu` the time is the thread's CPU time where
/// the platform gives it (Linux), so that waiting for a core on a shared
/// machine does not count.
fn bench_flight_with(
    m: &Mission,
    repeat: u32,
    observe_only: bool,
    cpu: bool,
) -> Result<(f64, f64)> {
    let mut best = f64::INFINITY;
    let mut sim_s = 0.0;
    for _ in 0..repeat.max(1) {
        let mut sim = Simulation::new(m.clone())?;
        if observe_only {
            sim.sensors_observe_only();
        }
        let t0 = std::time::Instant::now();
        let c0 = thread_cpu_s();
        while !sim.finished() {
            std::hint::black_box(sim.step());
        }
        let wall = t0.elapsed().as_secs_f64();
        let spent = match (c0, thread_cpu_s()) {
            (Some(a), Some(b)) if cpu && b > a => b - a,
            _ => wall,
        };
        best = best.min(spent);
        sim_s = sim.report(0.0).sim_time_s;
    }
    Ok((best, sim_s))
}

/// One measured condition.
#[derive(Debug, Clone, PartialEq)]
pub struct KernelFigure {
    pub condition: &'static str,
    pub ns_per_step: f64,
}

/// Steps between restarts from the initial state, so each condition stays
/// in its flight regime for the whole measurement.
const RESTART_EVERY: u32 = 500;

/// Times `steps` RK4 steps of `dt` (thread CPU time, best of `repeat`) in still air at:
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
                let c0 = thread_cpu_s();
                for _ in 0..steps / RESTART_EVERY {
                    let (x, n) =
                        model.steps_above_ground(std::hint::black_box(&x0), dt, RESTART_EVERY);
                    std::hint::black_box((x, n));
                }
                let wall = t0.elapsed().as_secs_f64();
                // Thread CPU time where there is one: waiting for a core on
                // a shared machine does not count.
                best = best.min(match (c0, thread_cpu_s()) {
                    (Some(a), Some(b)) if b > a => b - a,
                    _ => wall,
                });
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

/// Flies `m` in calm and in turbulent air, alternating, `repeat` times
/// each (the best of each: the machine's other load only ever slows a run
/// down, and alternating spreads a slow spell over both); `speed` flies
/// one and returns × real time.
pub fn turbulence_cost(
    m: &Mission,
    repeat: u32,
    mut speed: impl FnMut(&Mission) -> Result<f64>,
) -> Result<TurbulenceCost> {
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

    /// × real time of one headless flight of `m`, in wall time.
    pub fn wall_speed(m: &Mission) -> Result<f64> {
        let mut sim = Simulation::new(m.clone())?;
        let t0 = std::time::Instant::now();
        while !sim.finished() {
            std::hint::black_box(sim.step());
        }
        let wall = t0.elapsed().as_secs_f64();
        Ok(sim.report(0.0).sim_time_s / wall)
    }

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
