//! The initial condition: ground, hover, trimmed level flight or a full
//! state, checked and resolved.

use super::*;

pub(super) fn resolve_initial(
    ctx: &Ctx,
    s: &InitialSpec,
    af: &Airframe,
) -> Result<InitialCondition, MissionError> {
    let any_state = s.velocity_body.is_some()
        || s.quaternion.is_some()
        || s.euler_deg.is_some()
        || s.rates_body.is_some();
    let kind = s.kind.unwrap_or(if any_state || s.position_ned.is_some() {
        InitialKind::State
    } else {
        InitialKind::Ground
    });
    let p = match s.position_ned {
        Some(p) => finite3(ctx, "initial.position_ned", p)?,
        None => Vector3::zeros(),
    };
    above_ground(ctx, "initial.position_ned", &p)?;
    let heading = match s.heading_deg {
        Some(h) => finite(ctx, "initial.heading_deg", h)?.to_radians(),
        None => 0.0,
    };
    let forbid = |name: &str, present: bool| -> Result<(), MissionError> {
        if present {
            Err(ctx.err(
                format!("initial.{name}"),
                format!("is not used with kind = \"{}\"", kind_name(kind)),
            ))
        } else {
            Ok(())
        }
    };
    match kind {
        InitialKind::Ground | InitialKind::Hover => {
            forbid("velocity_body", s.velocity_body.is_some())?;
            forbid("quaternion", s.quaternion.is_some())?;
            forbid("euler_deg", s.euler_deg.is_some())?;
            forbid("rates_body", s.rates_body.is_some())?;
            forbid("airspeed_m_s", s.airspeed_m_s.is_some())?;
            let q = quat_from_vertical(VerticalEuler {
                phi_v: heading,
                theta_v: 0.0,
                psi_v: 0.0,
            });
            let on_ground = kind == InitialKind::Ground;
            let mut p = p;
            if on_ground {
                if p.z != 0.0 {
                    return Err(ctx.err(
                        "initial.position_ned",
                        format!("kind = \"ground\" needs z = 0, got {}", p.z),
                    ));
                }
                p.z = 0.0;
            } else if p.z >= 0.0 {
                return Err(ctx.err(
                    "initial.position_ned",
                    "kind = \"hover\" needs a position above the ground (z < 0)",
                ));
            }
            let state = State {
                p_ned: p,
                v_body: Vector3::zeros(),
                q: q.into_inner(),
                w_body: Vector3::zeros(),
            };
            Ok(InitialCondition::vtol(state, on_ground, af))
        }
        InitialKind::Level => {
            forbid("velocity_body", s.velocity_body.is_some())?;
            forbid("quaternion", s.quaternion.is_some())?;
            forbid("euler_deg", s.euler_deg.is_some())?;
            forbid("rates_body", s.rates_body.is_some())?;
            level_start(ctx, s, af, p, heading)
        }
        InitialKind::State => {
            forbid("heading_deg", s.heading_deg.is_some())?;
            forbid("airspeed_m_s", s.airspeed_m_s.is_some())?;
            state_start(ctx, s, af, p)
        }
    }
}

/// `kind = "level"`: trimmed level flight at the airspeed and heading.
fn level_start(
    ctx: &Ctx,
    s: &InitialSpec,
    af: &Airframe,
    p: Vector3<f64>,
    heading: f64,
) -> Result<InitialCondition, MissionError> {
    let v = positive(
        ctx,
        "initial.airspeed_m_s",
        s.airspeed_m_s.unwrap_or(CRUISE_M_S),
    )?;
    if v < af.stall_speed_m_s() {
        return Err(ctx.err(
            "initial.airspeed_m_s",
            format!(
                "{v} m/s is below the stall speed ({:.1} m/s)",
                af.stall_speed_m_s()
            ),
        ));
    }
    if p.z >= 0.0 {
        return Err(ctx.err(
            "initial.position_ned",
            "kind = \"level\" needs a position above the ground (z < 0)",
        ));
    }
    let (alpha, actuators) = crate::trim::level_trim(af, v)
        .map(|t| (t.alpha_rad, t.actuators))
        .map_err(|e| ctx.err("initial.airspeed_m_s", e.to_string()))?;
    let q = quat_from_euler(Euler {
        roll: 0.0,
        pitch: alpha,
        yaw: heading,
    });
    let v_body = Vector3::new(v * alpha.cos(), 0.0, v * alpha.sin());
    Ok(InitialCondition {
        state: State {
            p_ned: p,
            v_body,
            q: q.into_inner(),
            w_body: Vector3::zeros(),
        },
        on_ground: false,
        actuators,
        kind_level: true,
    })
}

/// `kind = "state"`: a full state, on the ground when at rest at z = 0.
fn state_start(
    ctx: &Ctx,
    s: &InitialSpec,
    af: &Airframe,
    p: Vector3<f64>,
) -> Result<InitialCondition, MissionError> {
    let q = match (s.quaternion, s.euler_deg) {
        (Some(_), Some(_)) => {
            return Err(ctx.err(
                "initial.euler_deg",
                "give either `quaternion` or `euler_deg`, not both",
            ))
        }
        (Some(q), None) => {
            for x in q {
                finite(ctx, "initial.quaternion", x)?;
            }
            let quat = Quaternion::new(q[0], q[1], q[2], q[3]);
            let n = quat.norm();
            if (n - 1.0).abs() > 1e-3 {
                return Err(ctx.err(
                    "initial.quaternion",
                    format!("must be a unit quaternion (norm {n:.6})"),
                ));
            }
            UnitQuaternion::new_normalize(quat)
        }
        (None, Some(e)) => {
            let e = finite3(ctx, "initial.euler_deg", e)?;
            quat_from_euler(Euler {
                roll: e.x.to_radians(),
                pitch: e.y.to_radians(),
                yaw: e.z.to_radians(),
            })
        }
        (None, None) => q_nose_down(),
    };
    let v_body = finite3(
        ctx,
        "initial.velocity_body",
        s.velocity_body.unwrap_or_default(),
    )?;
    let w_body = finite3(ctx, "initial.rates_body", s.rates_body.unwrap_or_default())?;
    let on_ground = p.z == 0.0 && v_body == Vector3::zeros() && w_body == Vector3::zeros();
    let state = State {
        p_ned: p,
        v_body,
        q: q.into_inner(),
        w_body,
    };
    Ok(InitialCondition::vtol(state, on_ground, af))
}

impl InitialCondition {
    /// A start under the VTOL cascade: rotors idle on the ground, at the
    /// hover throttle otherwise.
    fn vtol(state: State, on_ground: bool, af: &Airframe) -> Self {
        Self {
            state,
            on_ground,
            actuators: if on_ground {
                Actuators::default()
            } else {
                Actuators::hover(af)
            },
            kind_level: false,
        }
    }
}

pub(super) fn kind_name(k: InitialKind) -> &'static str {
    match k {
        InitialKind::Ground => "ground",
        InitialKind::Hover => "hover",
        InitialKind::Level => "level",
        InitialKind::State => "state",
    }
}
