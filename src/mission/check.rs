//! Checking and resolving the initial condition, the phases and the
//! scripted inputs into the plan the simulation flies.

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
            let (alpha, actuators) = crate::sim::level_trim_for(af, v)
                .map_err(|m| ctx.err("initial.airspeed_m_s", m))?;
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
        InitialKind::State => {
            forbid("heading_deg", s.heading_deg.is_some())?;
            forbid("airspeed_m_s", s.airspeed_m_s.is_some())?;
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
    }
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

pub(super) fn check_phase(
    ctx: &Ctx,
    i: usize,
    p: &PhaseSpec,
    af: &Airframe,
    fixed_wing_ok: bool,
) -> Result<PlannedPhase, MissionError> {
    let f = |n: &str| format!("phases[{i}].{n}");
    let kind = p.kind;
    let unused = |name: &str, present: bool| -> Result<(), MissionError> {
        if present {
            Err(ctx.err(f(name), format!("is not used by a `{}` phase", kind.name())))
        } else {
            Ok(())
        }
    };
    let allowed: &[&str] = match kind {
        PhaseKind::Takeoff => &["altitude_m", "climb_rate_m_s"],
        PhaseKind::Setpoints => &["duration_s", "steps"],
        PhaseKind::Vtol => &["waypoints", "speed_m_s"],
        PhaseKind::Transition => &[
            "strategy",
            "toward_ned",
            "airspeed_m_s",
            "reverse_at_pitch_deg",
        ],
        PhaseKind::FixedWing => &["waypoints", "airspeed_m_s"],
        PhaseKind::BackTransition => &[],
        PhaseKind::Land => &["climb_rate_m_s"],
    };
    let present = [
        ("altitude_m", p.altitude_m.is_some()),
        ("climb_rate_m_s", p.climb_rate_m_s.is_some()),
        ("duration_s", p.duration_s.is_some()),
        ("speed_m_s", p.speed_m_s.is_some()),
        ("steps", !p.steps.is_empty()),
        ("waypoints", !p.waypoints.is_empty()),
        ("strategy", p.strategy.is_some()),
        ("toward_ned", p.toward_ned.is_some()),
        ("airspeed_m_s", p.airspeed_m_s.is_some()),
        ("reverse_at_pitch_deg", p.reverse_at_pitch_deg.is_some()),
    ];
    for (name, is) in present {
        if !allowed.contains(&name) {
            unused(name, is)?;
        }
    }
    let timeout_s = match p.timeout_s {
        Some(t) => Some(positive(ctx, &f("timeout_s"), t)?),
        None => None,
    };
    let name = p
        .name
        .clone()
        .unwrap_or_else(|| format!("{} {}", kind.name(), i));
    let airspeed = |ctx: &Ctx, field: &str, v: Option<f64>| -> Result<f64, MissionError> {
        let v = positive(ctx, field, v.unwrap_or(CRUISE_M_S))?;
        if v < af.stall_speed_m_s() {
            return Err(ctx.err(
                field,
                format!(
                    "{v} m/s is below the stall speed ({:.1} m/s)",
                    af.stall_speed_m_s()
                ),
            ));
        }
        Ok(v)
    };
    let waypoints = |ctx: &Ctx, fw: bool| -> Result<Vec<Waypoint>, MissionError> {
        if p.waypoints.is_empty() {
            return Err(ctx.err(
                f("kind"),
                format!("a `{}` phase needs at least one waypoint", kind.name()),
            ));
        }
        p.waypoints
            .iter()
            .enumerate()
            .map(|(j, w)| {
                let g = |n: &str| format!("phases[{i}].waypoints[{j}].{n}");
                let p_ned = finite3(ctx, &g("position_ned"), w.position_ned)?;
                above_ground(ctx, &g("position_ned"), &p_ned)?;
                let default_r = if fw {
                    FW_ACCEPTANCE_M
                } else {
                    VTOL_ACCEPTANCE_M
                };
                let acceptance_radius_m = positive(
                    ctx,
                    &g("acceptance_radius_m"),
                    w.acceptance_radius_m.unwrap_or(default_r),
                )?;
                let hold_s = finite(ctx, &g("hold_s"), w.hold_s.unwrap_or(0.0))?;
                if hold_s < 0.0 {
                    return Err(ctx.err(g("hold_s"), format!("must be ≥ 0, got {hold_s}")));
                }
                if fw && w.hold_s.is_some() {
                    return Err(ctx.err(
                        g("hold_s"),
                        "a fixed-wing aircraft cannot hold at a waypoint",
                    ));
                }
                if fw && w.heading_deg.is_some() {
                    return Err(ctx.err(
                        g("heading_deg"),
                        "fixed-wing waypoints set no heading (the bearing follows the leg)",
                    ));
                }
                if !fw && w.airspeed_m_s.is_some() {
                    return Err(ctx.err(
                        g("airspeed_m_s"),
                        "VTOL waypoints take no airspeed (use the phase's speed_m_s)",
                    ));
                }
                let heading = match w.heading_deg {
                    Some(h) => Some(finite(ctx, &g("heading_deg"), h)?.to_radians()),
                    None => None,
                };
                let airspeed_m_s = match w.airspeed_m_s {
                    Some(v) => Some(airspeed(ctx, &g("airspeed_m_s"), Some(v))?),
                    None => None,
                };
                if fw && -p_ned.z < 20.0 {
                    return Err(ctx.err(
                        g("position_ned"),
                        format!(
                            "fixed-wing waypoints must be ≥ 20 m above the ground, got {} m",
                            -p_ned.z
                        ),
                    ));
                }
                Ok(Waypoint {
                    p_ned,
                    acceptance_radius_m,
                    hold_s,
                    heading,
                    airspeed_m_s,
                })
            })
            .collect()
    };
    let phase = match kind {
        PhaseKind::Takeoff => {
            let alt = positive(
                ctx,
                &f("altitude_m"),
                p.altitude_m
                    .ok_or_else(|| ctx.err(f("kind"), "a `takeoff` phase needs `altitude_m`"))?,
            )?;
            let rate = positive(ctx, &f("climb_rate_m_s"), p.climb_rate_m_s.unwrap_or(1.5))?;
            Phase::Takeoff {
                altitude_m: alt,
                climb_rate_m_s: rate,
            }
        }
        PhaseKind::Setpoints => {
            let d = positive(
                ctx,
                &f("duration_s"),
                p.duration_s
                    .ok_or_else(|| ctx.err(f("kind"), "a `setpoints` phase needs `duration_s`"))?,
            )?;
            if p.steps.is_empty() {
                return Err(ctx.err(
                    f("kind"),
                    "a `setpoints` phase needs at least one of [[phases.steps]]",
                ));
            }
            let mut prev = f64::NEG_INFINITY;
            for (j, s) in p.steps.iter().enumerate() {
                let g = |n: &str| format!("phases[{i}].steps[{j}].{n}");
                finite(ctx, &g("t_s"), s.t_s)?;
                if s.t_s < prev {
                    return Err(ctx.err(
                        g("t_s"),
                        format!(
                            "setpoint times must not go backwards ({} after {})",
                            s.t_s, prev
                        ),
                    ));
                }
                if s.t_s < 0.0 || s.t_s > d {
                    return Err(ctx.err(
                        g("t_s"),
                        format!("must be within the phase, 0..{d} s, got {}", s.t_s),
                    ));
                }
                prev = s.t_s;
                let given = [
                    ("position_ned", s.position_ned.is_some(), false),
                    ("heading_deg", s.heading_deg.is_some(), false),
                    ("altitude_m", s.altitude_m.is_some(), true),
                    ("airspeed_m_s", s.airspeed_m_s.is_some(), true),
                    ("bearing_deg", s.bearing_deg.is_some(), true),
                ];
                if !given.iter().any(|g| g.1) {
                    let what = if fixed_wing_ok {
                        "`altitude_m`, `airspeed_m_s` or `bearing_deg`"
                    } else {
                        "`position_ned` or `heading_deg`"
                    };
                    return Err(ctx.err(
                        format!("phases[{i}].steps[{j}]"),
                        format!("sets nothing: give {what}"),
                    ));
                }
                for (n, is, fw_only) in given {
                    if is && fw_only != fixed_wing_ok {
                        let msg = if fw_only {
                            "is a fixed-wing setpoint; before a `transition` (VTOL flight) a step takes `position_ned` and `heading_deg`"
                        } else {
                            "is a VTOL setpoint; in fixed-wing flight a step takes `altitude_m`, `airspeed_m_s` and `bearing_deg`"
                        };
                        return Err(ctx.err(g(n), msg));
                    }
                }
                if let Some(pn) = s.position_ned {
                    let v = finite3(ctx, &g("position_ned"), pn)?;
                    above_ground(ctx, &g("position_ned"), &v)?;
                }
                for (n, v) in [
                    ("heading_deg", s.heading_deg),
                    ("altitude_m", s.altitude_m),
                    ("bearing_deg", s.bearing_deg),
                ] {
                    if let Some(v) = v {
                        finite(ctx, &g(n), v)?;
                    }
                }
                if let Some(a) = s.altitude_m {
                    if a < 0.0 {
                        return Err(
                            ctx.err(g("altitude_m"), format!("is below the ground ({a} m)"))
                        );
                    }
                }
                if s.airspeed_m_s.is_some() {
                    airspeed(ctx, &g("airspeed_m_s"), s.airspeed_m_s)?;
                }
            }
            Phase::Setpoints {
                duration_s: d,
                steps: p.steps.clone(),
            }
        }
        PhaseKind::Vtol => Phase::Vtol {
            waypoints: waypoints(ctx, false)?,
            speed_m_s: positive(ctx, &f("speed_m_s"), p.speed_m_s.unwrap_or(3.0))?,
        },
        PhaseKind::Transition => {
            let toward_ned = match p.toward_ned {
                Some(t) => {
                    let v = finite3(ctx, &f("toward_ned"), t)?;
                    above_ground(ctx, &f("toward_ned"), &v)?;
                    Some(v)
                }
                None => None,
            };
            let rev = finite(
                ctx,
                &f("reverse_at_pitch_deg"),
                p.reverse_at_pitch_deg.unwrap_or(-10.0),
            )?;
            if !(-90.0..=0.0).contains(&rev) {
                return Err(ctx.err(
                    f("reverse_at_pitch_deg"),
                    format!("must be within -90..0 deg, got {rev}"),
                ));
            }
            if fixed_wing_ok {
                return Err(ctx.err(
                    f("kind"),
                    "a `transition` phase needs VTOL flight before it (this is already fixed-wing flight)",
                ));
            }
            Phase::Transition {
                strategy: p.strategy.unwrap_or_default(),
                toward_ned,
                airspeed_m_s: airspeed(ctx, &f("airspeed_m_s"), p.airspeed_m_s)?,
                reverse_at_pitch_deg: rev,
            }
        }
        PhaseKind::FixedWing => {
            if !fixed_wing_ok {
                return Err(ctx.err(
                    f("kind"),
                    "a `fixed_wing` phase needs a `transition` phase before it",
                ));
            }
            Phase::FixedWing {
                waypoints: waypoints(ctx, true)?,
                airspeed_m_s: airspeed(ctx, &f("airspeed_m_s"), p.airspeed_m_s)?,
            }
        }
        PhaseKind::BackTransition => {
            if !fixed_wing_ok {
                return Err(ctx.err(
                    f("kind"),
                    "a `back_transition` phase needs fixed-wing flight before it",
                ));
            }
            Phase::BackTransition
        }
        PhaseKind::Land => Phase::Land {
            climb_rate_m_s: positive(ctx, &f("climb_rate_m_s"), p.climb_rate_m_s.unwrap_or(0.8))?,
        },
    };
    if matches!(kind, PhaseKind::Takeoff | PhaseKind::Vtol | PhaseKind::Land) && fixed_wing_ok {
        return Err(ctx.err(
            f("kind"),
            format!(
                "a `{}` phase cannot follow fixed-wing flight without a `back_transition`",
                kind.name()
            ),
        ));
    }
    Ok(PlannedPhase {
        name,
        kind,
        phase,
        timeout_s,
    })
}

pub(super) fn check_inputs(
    ctx: &Ctx,
    inputs: &[InputSpec],
    ts: f64,
    duration_s: Option<f64>,
) -> Result<Vec<TimedInput>, MissionError> {
    use crate::sim::SetpointCommand as C;
    let mut prev = 0.0;
    let mut out = Vec::new();
    for (i, s) in inputs.iter().enumerate() {
        let f = |n: &str| format!("inputs[{i}].{n}");
        finite(ctx, &f("t"), s.t)?;
        if s.t < 0.0 {
            return Err(ctx.err(f("t"), format!("must be ≥ 0 s, got {}", s.t)));
        }
        if s.t < prev {
            return Err(ctx.err(
                f("t"),
                format!("input times must not go backwards ({} after {prev})", s.t),
            ));
        }
        let k = (s.t / ts).round();
        if (s.t / ts - k).abs() > 1e-6 {
            return Err(ctx.err(
                f("t"),
                format!(
                    "must fall on a control step (a multiple of {ts} s), got {}",
                    s.t
                ),
            ));
        }
        if let Some(d) = duration_s {
            if s.t > d + 1e-9 {
                return Err(ctx.err(
                    f("t"),
                    format!(
                        "is after the end of the flight (duration = {d} s), got {}",
                        s.t
                    ),
                ));
            }
        }
        prev = s.t;
        let fields = [
            ("north_m", s.north_m),
            ("east_m", s.east_m),
            ("up_m", s.up_m),
            ("delta_deg", s.delta_deg),
            ("delta_m", s.delta_m),
            ("delta_m_s", s.delta_m_s),
        ];
        let wanted: &[&str] = match s.command {
            InputKind::Move => &["north_m", "east_m", "up_m"],
            InputKind::Turn => &["delta_deg"],
            InputKind::Altitude => &["delta_m"],
            InputKind::Airspeed => &["delta_m_s"],
            _ => &[],
        };
        let command = match s.command {
            InputKind::Move => "move",
            InputKind::Turn => "turn",
            InputKind::Altitude => "altitude",
            InputKind::Airspeed => "airspeed",
            InputKind::Transition => "transition",
            InputKind::BackTransition => "back_transition",
            InputKind::Land => "land",
        };
        for (n, v) in fields {
            match v {
                Some(_) if !wanted.contains(&n) => {
                    let takes = if wanted.is_empty() {
                        "no fields".to_string()
                    } else {
                        wanted
                            .iter()
                            .map(|w| format!("`{w}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    };
                    return Err(ctx.err(
                        f(n),
                        format!("is not used by a `{command}` command (it takes {takes})"),
                    ));
                }
                Some(x) => {
                    finite(ctx, &f(n), x)?;
                }
                None => {}
            }
        }
        let g = |v: Option<f64>| v.unwrap_or(0.0);
        let command = match s.command {
            InputKind::Move => C::Move {
                north_m: g(s.north_m),
                east_m: g(s.east_m),
                up_m: g(s.up_m),
            },
            InputKind::Turn => C::Turn {
                delta_deg: g(s.delta_deg),
            },
            InputKind::Altitude => C::Altitude {
                delta_m: g(s.delta_m),
            },
            InputKind::Airspeed => C::Airspeed {
                delta_m_s: g(s.delta_m_s),
            },
            InputKind::Transition => C::Transition,
            InputKind::BackTransition => C::BackTransition,
            InputKind::Land => C::Land,
        };
        out.push(TimedInput { t: s.t, command });
    }
    Ok(out)
}
