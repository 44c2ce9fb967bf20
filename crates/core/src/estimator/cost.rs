//! What one control period of the sensors and the estimator costs, for
//! `vskye-viz bench` (kept apart from the estimator it measures).

use super::{Estimator, EstimatorParams, Init};
use crate::sensors::{Readings, SensorSuite, SensorsConfig, Truth, GRAVITY_M_S2};
use nalgebra::Vector3;

/// Cost of one control period of sensors + estimator (ns), for
/// `vskye-viz bench`: a hover is sampled at every physics
/// substep (`physics_dt_s`) and the estimator updated every
/// `control_dt_s`, for `periods` periods; best of `repeat`. Builds the
/// `Truth` too, as the simulation will, at the substeps where a sensor is
/// due (`SensorSuite::next_due_s`).
pub fn control_period_cost_ns(
    sensors: &SensorsConfig,
    est: &EstimatorParams,
    physics_dt_s: f64,
    control_dt_s: f64,
    periods: u32,
    repeat: u32,
) -> f64 {
    let q_nd = crate::frames::q_nose_down();
    let substeps = (control_dt_s / physics_dt_s).round().max(1.0) as u32;
    // A hover in a light wind, as the plant hands it over: state, the
    // non-gravity force (here: thrust balancing the weight) and the wind.
    let mass_kg = 0.748;
    let mut state = crate::dynamics::State {
        p_ned: Vector3::new(0.0, 0.0, -50.0),
        v_body: Vector3::new(0.01, 0.02, -0.01),
        q: q_nd.into_inner(),
        w_body: Vector3::new(0.001, -0.002, 0.05),
    };
    let force_body = Vector3::new(-mass_kg * GRAVITY_M_S2, 0.0, 0.0);
    let wind_ned = Vector3::new(1.0, 0.5, 0.0);
    let mut best = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let mut suite = SensorSuite::new(sensors, 1);
        let init = Init {
            attitude: Some(q_nd),
            p_ned: Vector3::new(0.0, 0.0, -50.0),
            v_ned: Vector3::zeros(),
        };
        let mut e = Estimator::new(est, &init);
        let mut readings = Readings::default();
        let t0 = std::time::Instant::now();
        let mut k: u64 = 0;
        for period in 0..periods {
            for _ in 0..substeps {
                k += 1;
                state.p_ned.x += 1e-5;
                let t = k as f64 * physics_dt_s;
                if t < suite.next_due_s() {
                    continue;
                }
                let truth = Truth::from_state(
                    t,
                    std::hint::black_box(&state),
                    &force_body,
                    mass_kg,
                    &wind_ned,
                );
                suite.sample(&truth, &mut readings);
            }
            let t = (period + 1) as f64 * control_dt_s;
            std::hint::black_box(e.update(t, control_dt_s, &mut readings));
        }
        best = best.min(t0.elapsed().as_secs_f64());
    }
    best / periods.max(1) as f64 * 1e9
}
