//! Physics checks against equilibria, conservation laws and analytic
//! responses of the 6-DoF model.

use nalgebra::{Matrix3, Vector3};
use vskye_core::control::{mix, Virtual};
use vskye_core::dynamics::{derivative, inertia, loads, rk4_step, State};
use vskye_core::frames::{q_nose_down, quat_from_vertical, VerticalEuler};
use vskye_core::params::Airframe;
use vskye_core::rotors::Actuators;

fn deriv(af: &Airframe, s: &State, act: &Actuators) -> State {
    derivative(af, s, act, &Vector3::zeros())
}

fn hover(af: &Airframe, heading: f64) -> (State, Actuators) {
    let h = af.hover_throttle();
    let q = quat_from_vertical(VerticalEuler {
        phi_v: heading,
        theta_v: 0.0,
        psi_v: 0.0,
    });
    (
        State {
            p_ned: Vector3::new(3.0, -2.0, -200.0),
            v_body: Vector3::zeros(),
            q: q.into_inner(),
            w_body: Vector3::zeros(),
        },
        Actuators {
            delta_r: -h,
            delta_l: -h,
            lambda_r: 0.0,
            lambda_l: 0.0,
        },
    )
}

#[test]
fn hover_at_the_exact_throttle_is_an_equilibrium_at_any_heading() {
    let af = Airframe::default();
    for heading in [0.0, 0.7, -2.5] {
        let (s, act) = hover(&af, heading);
        let d = deriv(&af, &s, &act);
        assert!(d.v_body.norm() < 1e-9, "linear acceleration {:?}", d.v_body);
        assert!(
            d.w_body.norm() < 1e-9,
            "angular acceleration {:?}",
            d.w_body
        );
        assert!(d.p_ned.norm() < 1e-12);
    }
    // And it stays put over 10 s of integration (1 ms RK4).
    let (mut s, act) = hover(&af, 0.3);
    let p0 = s.p_ned;
    for _ in 0..10_000 {
        s = rk4_step(&af, &s, &act, &Vector3::zeros(), 1e-3);
    }
    assert!((s.p_ned - p0).norm() < 1e-6, "drifted {:?}", s.p_ned - p0);
}

#[test]
fn torque_free_tumbling_conserves_energy_and_angular_momentum() {
    // No gravity, no air, no thrust: Euler's equations of a free body.
    let af = Airframe {
        gravity_m_s2: 0.0,
        air_density: 0.0,
        ixz: 0.004,
        ..Airframe::default()
    };
    let j: Matrix3<f64> = inertia(&af);
    let mut s = State {
        p_ned: Vector3::zeros(),
        v_body: Vector3::zeros(),
        q: q_nose_down().into_inner(),
        w_body: Vector3::new(1.3, -2.1, 0.6),
    };
    let energy = |s: &State| 0.5 * s.w_body.dot(&(j * s.w_body));
    let momentum_ned = |s: &State| s.attitude() * (j * s.w_body);
    let (e0, h0) = (energy(&s), momentum_ned(&s));
    let act = Actuators::default();
    let mut worst_norm: f64 = 0.0;
    for _ in 0..10_000 {
        s = rk4_step(&af, &s, &act, &Vector3::zeros(), 1e-3);
        worst_norm = worst_norm.max((s.q.norm() - 1.0).abs());
    }
    // Renormalised every step (to rounding: a few ulps of 1).
    assert!(worst_norm < 1e-15, "|q| drifted by {worst_norm:e}");
    let de = (energy(&s) - e0).abs() / e0;
    let dh = (momentum_ned(&s) - h0).norm() / h0.norm();
    assert!(de < 1e-9, "relative energy change {de:e}");
    assert!(dh < 1e-9, "relative angular momentum change {dh:e}");
    // It really tumbled (intermediate-axis motion), so the test means something.
    assert!((s.w_body - Vector3::new(1.3, -2.1, 0.6)).norm() > 0.1);
}

#[test]
fn free_fall_matches_g() {
    let af = Airframe {
        air_density: 0.0,
        ..Airframe::default()
    };
    let (mut s, _) = hover(&af, 0.4);
    let z0 = s.p_ned.z;
    for _ in 0..2000 {
        s = rk4_step(&af, &s, &Actuators::default(), &Vector3::zeros(), 1e-3);
    }
    // z = z0 + ½ g t² and v = g t at t = 2 s (RK4 is exact on this quadratic).
    assert!(
        (s.p_ned.z - z0 - 0.5 * 9.81 * 4.0).abs() < 1e-9,
        "{}",
        s.p_ned.z - z0
    );
    assert!((s.v_ned() - Vector3::new(0.0, 0.0, 9.81 * 2.0)).norm() < 1e-9);
}

#[test]
fn falling_with_air_reaches_the_broadside_terminal_speed() {
    // Nose down, falling along X_B: α = 0, so D = ½ρV²S·C_D0 balances mg.
    let af = Airframe::default();
    let (mut s, _) = hover(&af, 0.0);
    for _ in 0..120_000 {
        s = rk4_step(&af, &s, &Actuators::default(), &Vector3::zeros(), 1e-3);
    }
    let v_t =
        (2.0 * af.mass_kg * af.gravity_m_s2 / (af.air_density * af.wing_area_m2 * af.cd0)).sqrt();
    assert!(
        (s.v_ned().z - v_t).abs() < 1e-3 * v_t,
        "{} vs {v_t}",
        s.v_ned().z
    );
}

#[test]
fn counter_rotating_reaction_torques_cancel_in_symmetric_hover() {
    let af = Airframe::default();
    let (s, act) = hover(&af, 0.0);
    let d = deriv(&af, &s, &act);
    assert!(d.w_body.x.abs() < 1e-12 && d.w_body.z.abs() < 1e-12);
    // With one rotor's reaction torque alone the aircraft would spin about X_B.
    let one = Airframe {
        k_thrust_n: 0.0,
        ..af.clone()
    };
    let d1 = deriv(
        &one,
        &s,
        &Actuators {
            delta_l: 0.0,
            ..act
        },
    );
    assert!(
        (d1.w_body.x - af.k_torque_nm * act.delta_r / af.ixx).abs() < 1e-3,
        "{}",
        d1.w_body.x
    );
}

#[test]
fn control_effectiveness_in_hover_matches_section_3() {
    // Finite differences of the full model about hover, per unit virtual input.
    let af = Airframe::default();
    let (s, act0) = hover(&af, 0.0);
    let u0 = Virtual {
        u4: -af.hover_throttle(),
        ..Default::default()
    };
    assert_eq!(mix(&u0), act0);
    let h = 1e-6;
    let d0 = deriv(&af, &s, &act0);
    let probe = |u: Virtual| {
        let d = deriv(&af, &s, &mix(&u));
        let accel_ned = s.attitude() * (d.v_body - d0.v_body) / h;
        ((d.w_body - d0.w_body) / h, accel_ned)
    };
    let (w1, _) = probe(Virtual { u1: h, ..u0 });
    let (w2, _) = probe(Virtual { u2: h, ..u0 });
    let (w3, _) = probe(Virtual { u3: h, ..u0 });
    let (_, a4) = probe(Virtual {
        u4: u0.u4 + h,
        ..u0
    });
    // §3 quotes one decimal (±0.05). Its 38.5 is 38.449 rounded twice
    // (y_m k_T δ_h / Ixx = 38.449), hence ±0.06 on that one.
    assert!((w1.z - 137.5).abs() < 0.05, "u1 → ṙ {}", w1.z);
    assert!((w2.y + 61.3).abs() < 0.05, "u2 → q̇ {}", w2.y);
    assert!((w3.x - 38.5).abs() < 0.06, "u3 → ṗ {}", w3.x);
    assert!((a4.z - 26.2).abs() < 0.05, "u4 → z̈ {}", a4.z);
}

#[test]
fn ground_holds_the_aircraft_until_thrust_exceeds_weight() {
    use vskye_core::dynamics::{GroundEvent, Plant};
    let af = Airframe::default();
    let s = State {
        p_ned: Vector3::zeros(),
        v_body: Vector3::zeros(),
        q: q_nose_down().into_inner(),
        w_body: Vector3::zeros(),
    };
    let h = af.hover_throttle();
    let mut plant = Plant::new(af.clone(), s, true, Actuators::default());
    // 99 % of the hover thrust: stays on the ground, exactly.
    let low = Actuators {
        delta_r: -0.99 * h,
        delta_l: -0.99 * h,
        ..Default::default()
    };
    for _ in 0..1000 {
        assert_eq!(plant.step(&low, 1e-3), None);
    }
    assert_eq!(plant.state.p_ned, Vector3::zeros());
    // 110 %: lifts off and climbs at 0.1 g.
    let high = Actuators {
        delta_r: -1.1 * h,
        delta_l: -1.1 * h,
        ..Default::default()
    };
    assert_eq!(plant.step(&high, 1e-3), Some(GroundEvent::LiftOff));
    for _ in 0..999 {
        plant.step(&high, 1e-3);
    }
    let z_expect = -0.5 * 0.1 * 9.81 * 1.0;
    assert!(
        (plant.state.p_ned.z - z_expect).abs() < 2e-3,
        "{}",
        plant.state.p_ned.z
    );
    // 90 % thrust: it sinks back at 0.1 g, touches down softly and rests.
    let sink = Actuators {
        delta_r: -0.9 * h,
        delta_l: -0.9 * h,
        ..Default::default()
    };
    let mut touchdown = None;
    for _ in 0..6000 {
        if let Some(e) = plant.step(&sink, 1e-3) {
            touchdown = Some(e);
        }
        assert!(plant.state.p_ned.z <= 0.0);
    }
    match touchdown {
        Some(GroundEvent::Touchdown { speed_m_s, .. }) => {
            // 1 s up at +0.1 g, 1 s braking at −0.1 g: apex 0.981 m, so the
            // touchdown is at √(2·0.1g·0.981) = 1.387 m/s less ~0.5 % of drag.
            assert!((speed_m_s - 1.387).abs() < 0.015, "{speed_m_s}")
        }
        other => panic!("expected a touchdown, got {other:?}"),
    }
    assert!(plant.on_ground && !plant.crashed);
}

#[test]
fn a_fast_impact_is_a_crash() {
    use vskye_core::dynamics::{GroundEvent, Plant};
    let af = Airframe::default();
    let s = State {
        p_ned: Vector3::new(0.0, 0.0, -20.0),
        v_body: Vector3::zeros(),
        q: q_nose_down().into_inner(),
        w_body: Vector3::zeros(),
    };
    let mut plant = Plant::new(af, s, false, Actuators::default());
    let mut last = None;
    for _ in 0..5000 {
        if let Some(e) = plant.step(&Actuators::default(), 1e-3) {
            last = Some(e);
        }
    }
    match last {
        Some(GroundEvent::Crash { speed_m_s, .. }) => assert!(speed_m_s > 15.0, "{speed_m_s}"),
        other => panic!("expected a crash, got {other:?}"),
    }
    assert!(plant.crashed && plant.state.p_ned.z == 0.0);
}

/// The integrator's folded form (specific forces, Stevens & Lewis' inertia
/// coefficients, the aerodynamic moment through its lever arm) against
/// Newton-Euler written out from the loads, J and J⁻¹, over a spread of
/// states, actuator positions and winds.
#[test]
fn the_folded_derivative_is_newton_euler_from_the_loads() {
    let centred = Airframe {
        ixz: 0.004,
        ..Airframe::default()
    };
    // The build imperfections, the lateral CG's aerodynamic lever included.
    let imperfect = Airframe {
        thrust_scale: [1.04, 0.97],
        tilt_offset_deg: [0.9, -0.7],
        cg_y_m: 0.008,
        ..centred.clone()
    };
    for af in [centred, imperfect] {
        folded_derivative_matches_newton_euler(&af);
    }
}

fn folded_derivative_matches_newton_euler(af: &Airframe) {
    let af = af.clone();
    let j: Matrix3<f64> = inertia(&af);
    let j_inv = j.try_inverse().unwrap();
    let h = af.hover_throttle();
    let mut worst: f64 = 0.0;
    for i in 0..200 {
        let t = i as f64;
        let s = State {
            p_ned: Vector3::new(1.0, 2.0, -50.0),
            v_body: Vector3::new(
                12.0 * (0.37 * t).sin(),
                2.0 * (1.1 * t).cos(),
                9.0 * (0.71 * t).sin(),
            ),
            q: quat_from_vertical(VerticalEuler {
                phi_v: 0.3 * t,
                theta_v: 1.4 * (0.13 * t).sin(),
                psi_v: 0.5 * (0.29 * t).cos(),
            })
            .into_inner(),
            w_body: Vector3::new(
                (0.9 * t).sin(),
                1.5 * (0.4 * t).cos(),
                -0.7 * (1.3 * t).sin(),
            ),
        };
        let act = Actuators {
            delta_r: -h * (1.0 + 0.3 * (0.5 * t).sin()),
            delta_l: -h * (1.0 - 0.2 * (0.8 * t).cos()),
            lambda_r: 0.6 * (0.33 * t).sin(),
            lambda_l: -0.5 * (0.21 * t).cos(),
        };
        let wind = if i % 2 == 0 {
            Vector3::zeros()
        } else {
            Vector3::new(4.0, -3.0, 1.0)
        };
        let l = loads(&af, &s, &act, &wind);
        let w = s.w_body;
        let v_dot = l.force_body / af.mass_kg - w.cross(&s.v_body);
        let w_dot = j_inv * (l.moment_body - w.cross(&(j * w)));
        let d = derivative(&af, &s, &act, &wind);
        let scale = 1.0 + v_dot.norm() + w_dot.norm();
        worst = worst
            .max((d.v_body - v_dot).norm() / scale)
            .max((d.w_body - w_dot).norm() / scale)
            .max((d.p_ned - s.attitude() * s.v_body).norm() / (1.0 + s.v_body.norm()));
        let q_dot = s.q * nalgebra::Quaternion::new(0.0, w.x, w.y, w.z) * 0.5;
        worst = worst.max((d.q - q_dot).norm());
    }
    assert!(worst < 1e-12, "worst relative difference {worst:e}");
}

/// The rotor loads at rest in still air (no aerodynamics, gravity has no
/// moment): the whole moment is the rotors'.
fn rotor_moment_and_force(af: &Airframe, act: &Actuators) -> (Vector3<f64>, Vector3<f64>) {
    let (s, _) = hover(af, 0.0);
    let l = loads(af, &s, act, &Vector3::zeros());
    let gravity = s.attitude().inverse_transform_vector(&Vector3::new(
        0.0,
        0.0,
        af.mass_kg * af.gravity_m_s2,
    ));
    (l.moment_body, l.force_body - gravity)
}

fn assert_close(what: &str, got: Vector3<f64>, want: Vector3<f64>) {
    assert!(
        (got - want).norm() < 1e-12 * (1.0 + want.norm()),
        "{what}: {got:?}, analytic {want:?}"
    );
}

/// `thrust_scale = [s_R, s_L]` at equal throttle δ, untilted: thrust
/// k_T δ (s_R + s_L) along X_B; the thrust differential about the arms
/// ±y gives M_z = y k_T δ (s_L − s_R), the reaction torques no longer
/// cancel: M_x = k_τ δ (s_R − s_L).
#[test]
fn thrust_scale_scales_each_rotors_thrust_and_reaction_torque() {
    let af = Airframe {
        thrust_scale: [1.05, 0.95],
        ..Airframe::default()
    };
    let d = -af.hover_throttle();
    let act = Actuators {
        delta_r: d,
        delta_l: d,
        lambda_r: 0.0,
        lambda_l: 0.0,
    };
    let (m, f) = rotor_moment_and_force(&af, &act);
    let (k, kq, y) = (af.k_thrust_n, af.k_torque_nm, af.rotor_y_m);
    assert_close("force", f, Vector3::new(k * d * (1.05 + 0.95), 0.0, 0.0));
    let want = Vector3::new(kq * d * (1.05 - 0.95), 0.0, y * k * d * (0.95 - 1.05));
    assert_close("moment", m, want);
    assert!(m.x.abs() > 1e-3 && m.z.abs() > 0.1, "{m:?}");
    // Balance: the throttles that equalise the thrusts (δ_i s_i equal)
    // leave no thrust moment, and the torques still cancel.
    let balanced = Actuators {
        delta_r: d / 1.05,
        delta_l: d / 0.95,
        ..act
    };
    let (m, _) = rotor_moment_and_force(&af, &balanced);
    assert!(m.norm() < 1e-12, "{m:?}");
}

/// `tilt_offset_deg` adds to the actuated tilt: a collective offset o
/// turns the thrust vector by exactly o about Y_B and pitches by
/// M_y = −2 x k_T δ sin o; a differential offset (+o, −o) rolls by
/// M_x = −2 y k_T δ sin o and yaws through the reaction torques by
/// M_z = −2 k_τ δ sin o.
#[test]
fn tilt_offset_rotates_the_thrust_by_the_offset() {
    let nominal = Airframe::default();
    let o_deg: f64 = 0.8;
    let o = o_deg.to_radians();
    let d = -nominal.hover_throttle();
    let lambda = 0.1;
    let act = Actuators {
        delta_r: d,
        delta_l: d,
        lambda_r: lambda,
        lambda_l: lambda,
    };
    let collective = Airframe {
        tilt_offset_deg: [o_deg, o_deg],
        ..nominal.clone()
    };
    let (_, f0) = rotor_moment_and_force(&nominal, &act);
    let (_, f1) = rotor_moment_and_force(&collective, &act);
    // Angle from f0 to f1 about +Y_B (a positive tilt turns X_B toward −Z_B).
    let turned = (f0.cross(&f1).y).atan2(f0.dot(&f1));
    assert!((turned - o).abs() < 1e-12, "turned {turned}, offset {o}");
    assert!((f1.norm() - f0.norm()).abs() < 1e-12);

    let (k, kq, x, y) = (
        nominal.k_thrust_n,
        nominal.k_torque_nm,
        nominal.rotor_x_m,
        nominal.rotor_y_m,
    );
    let level = Actuators {
        lambda_r: 0.0,
        lambda_l: 0.0,
        ..act
    };
    let (m, _) = rotor_moment_and_force(&collective, &level);
    assert_close(
        "collective",
        m,
        Vector3::new(0.0, -2.0 * x * k * d * o.sin(), 0.0),
    );
    let differential = Airframe {
        tilt_offset_deg: [o_deg, -o_deg],
        ..nominal.clone()
    };
    let (m, _) = rotor_moment_and_force(&differential, &level);
    let want = Vector3::new(-2.0 * y * k * d * o.sin(), 0.0, -2.0 * kq * d * o.sin());
    assert_close("differential", m, want);
}

/// `cg_y_m` = c puts the hubs at y = ±y_m − c: equal thrusts T (total,
/// along X_B) then have the moment r × F = (0, −c, 0) × (T, 0, 0), i.e.
/// M_z = c T; the air's force F_a, acting at the aerodynamic centre
/// (−x_AC, −c, 0), adds (−c F_z, 0, c F_x) to its moment.
#[test]
fn lateral_cg_offset_moves_the_moment_of_equal_thrusts() {
    let nominal = Airframe::default();
    let c = 0.006;
    let off = Airframe {
        cg_y_m: c,
        ..nominal.clone()
    };
    let d = -nominal.hover_throttle();
    let act = Actuators {
        delta_r: d,
        delta_l: d,
        lambda_r: 0.0,
        lambda_l: 0.0,
    };
    let (m0, f) = rotor_moment_and_force(&nominal, &act);
    assert!(m0.norm() < 1e-15, "{m0:?}");
    let (m, _) = rotor_moment_and_force(&off, &act);
    let t = 2.0 * nominal.k_thrust_n * d;
    assert!((f.x - t).abs() < 1e-12);
    assert_close("rotors", m, Vector3::new(0.0, 0.0, c * t));

    // In forward flight with the rotors off, only the air acts.
    let s = State {
        p_ned: Vector3::new(0.0, 0.0, -100.0),
        v_body: Vector3::new(15.0, 0.5, 1.2),
        q: q_nose_down().into_inner(),
        w_body: Vector3::zeros(),
    };
    let still = Vector3::zeros();
    let a0 = loads(&nominal, &s, &Actuators::default(), &still).aero;
    let a1 = loads(&off, &s, &Actuators::default(), &still).aero;
    assert_eq!(a0.force_body, a1.force_body);
    let fa = a0.force_body;
    assert!(fa.z.abs() > 1.0, "{fa:?}");
    assert_close(
        "air",
        a1.moment_body - a0.moment_body,
        Vector3::new(-c * fa.z, 0.0, c * fa.x),
    );
}

/// The nominal build values leave the model exactly as without them, bit
/// for bit (the shipped missions' goldens rely on it; −0 included).
#[test]
fn nominal_build_values_change_no_bit() {
    let af = Airframe::default();
    assert_eq!(af.thrust_scale, [1.0, 1.0]);
    assert_eq!(af.tilt_offset_deg, [0.0, 0.0]);
    assert_eq!(af.cg_y_m, 0.0);
    let (s, _) = hover(&af, 0.4);
    let act = Actuators {
        delta_r: -0.4,
        delta_l: 0.3,
        lambda_r: -0.0,
        lambda_l: 0.2,
    };
    let l = loads(&af, &s, &act, &Vector3::zeros());
    let bits = |v: Vector3<f64>| v.map(f64::to_bits);
    // Written out from vskye-model.md §2 in the crate's order of operations.
    let axis = |lam: f64| Vector3::new(lam.cos(), 0.0, -lam.sin());
    let (a_r, a_l) = (axis(act.lambda_r), axis(act.lambda_l));
    let (t_r, t_l) = (
        af.k_thrust_n * act.delta_r * a_r,
        af.k_thrust_n * act.delta_l * a_l,
    );
    let r_r = Vector3::new(-af.rotor_x_m, af.rotor_y_m, 0.0);
    let r_l = Vector3::new(-af.rotor_x_m, -af.rotor_y_m, 0.0);
    let m = r_r.cross(&t_r)
        + r_l.cross(&t_l)
        + af.k_torque_nm * act.delta_r * a_r
        + -af.k_torque_nm * act.delta_l * a_l;
    assert_eq!(bits(l.moment_body), bits(m + l.aero.moment_body));
}
