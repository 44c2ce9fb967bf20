//! Checking and resolving the `[[phases]]`: the keys each kind takes, its
//! waypoints or timed steps, its defaults, and which kind may follow which.

use super::*;

/// The keys a phase kind takes besides `kind`, `name` and `timeout_s`.
fn allowed_keys(kind: PhaseKind) -> &'static [&'static str] {
    match kind {
        PhaseKind::Takeoff => &["altitude_m", "climb_rate_m_s", "weathervane"],
        PhaseKind::Setpoints => &["duration_s", "steps", "weathervane"],
        PhaseKind::Vtol => &["waypoints", "speed_m_s", "weathervane"],
        PhaseKind::Transition => &[
            "strategy",
            "toward_ned",
            "airspeed_m_s",
            "reverse_at_pitch_deg",
        ],
        PhaseKind::FixedWing => &["waypoints", "airspeed_m_s"],
        PhaseKind::BackTransition => &[],
        PhaseKind::Land => &["climb_rate_m_s", "weathervane"],
    }
}

/// One phase checked against its kind and its place in the mission
/// (`fixed_wing_ok`: the aircraft is wing-borne when it starts).
pub(super) fn check_phase(
    ctx: &Ctx,
    i: usize,
    p: &PhaseSpec,
    af: &Airframe,
    transition: &TransitionParams,
    fixed_wing_ok: bool,
) -> Result<PlannedPhase, MissionError> {
    let pc = PhaseCtx {
        ctx,
        i,
        p,
        af,
        fixed_wing_ok,
    };
    pc.check_keys()?;
    let timeout_s = match p.timeout_s {
        Some(t) => Some(positive(ctx, &pc.f("timeout_s"), t)?),
        None => None,
    };
    let name = p
        .name
        .clone()
        .unwrap_or_else(|| format!("{} {}", p.kind.name(), i));
    let phase = match p.kind {
        PhaseKind::Takeoff => pc.takeoff()?,
        PhaseKind::Setpoints => pc.setpoints()?,
        PhaseKind::Vtol => Phase::Vtol {
            waypoints: pc.waypoints(false)?,
            speed_m_s: positive(
                ctx,
                &pc.f("speed_m_s"),
                p.speed_m_s.unwrap_or(VTOL_LEG_SPEED_M_S),
            )?,
        },
        PhaseKind::Transition => pc.transition(transition)?,
        PhaseKind::FixedWing => {
            pc.needs(fixed_wing_ok, "a `transition` phase before it")?;
            Phase::FixedWing {
                waypoints: pc.waypoints(true)?,
                airspeed_m_s: pc.airspeed(&pc.f("airspeed_m_s"), p.airspeed_m_s)?,
            }
        }
        PhaseKind::BackTransition => {
            pc.needs(fixed_wing_ok, "fixed-wing flight before it")?;
            Phase::BackTransition
        }
        PhaseKind::Land => Phase::Land {
            climb_rate_m_s: positive(
                ctx,
                &pc.f("climb_rate_m_s"),
                p.climb_rate_m_s.unwrap_or(LAND_RATE_M_S),
            )?,
        },
    };
    if matches!(
        p.kind,
        PhaseKind::Takeoff | PhaseKind::Vtol | PhaseKind::Land
    ) && fixed_wing_ok
    {
        return Err(ctx.err(
            pc.f("kind"),
            format!(
                "a `{}` phase cannot follow fixed-wing flight without a `back_transition`",
                p.kind.name()
            ),
        ));
    }
    Ok(PlannedPhase {
        name,
        kind: p.kind,
        phase,
        timeout_s,
        weathervane: p.weathervane,
    })
}

/// The phase being checked, with what its checks need.
struct PhaseCtx<'a> {
    ctx: &'a Ctx<'a>,
    i: usize,
    p: &'a PhaseSpec,
    af: &'a Airframe,
    fixed_wing_ok: bool,
}

impl PhaseCtx<'_> {
    /// The dotted path of a key of this phase.
    fn f(&self, n: &str) -> String {
        format!("phases[{}].{n}", self.i)
    }

    /// Every key given is one this kind takes.
    fn check_keys(&self) -> Result<(), MissionError> {
        let p = self.p;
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
            ("weathervane", p.weathervane.is_some()),
        ];
        let allowed = allowed_keys(p.kind);
        match present
            .iter()
            .find(|(name, is)| *is && !allowed.contains(name))
        {
            Some((name, _)) => Err(self.ctx.err(
                self.f(name),
                format!("is not used by a `{}` phase", p.kind.name()),
            )),
            None => Ok(()),
        }
    }

    /// Fails with "a `KIND` phase needs WHAT" unless `ok`.
    fn needs(&self, ok: bool, what: &str) -> Result<(), MissionError> {
        if ok {
            return Ok(());
        }
        Err(self.ctx.err(
            self.f("kind"),
            format!("a `{}` phase needs {what}", self.p.kind.name()),
        ))
    }

    /// An airspeed (default: cruise) above the stall speed.
    fn airspeed(&self, field: &str, v: Option<f64>) -> Result<f64, MissionError> {
        let v = positive(self.ctx, field, v.unwrap_or(CRUISE_M_S))?;
        let stall = self.af.stall_speed_m_s();
        if v < stall {
            return Err(self.ctx.err(
                field,
                format!("{v} m/s is below the stall speed ({stall:.1} m/s)"),
            ));
        }
        Ok(v)
    }

    fn takeoff(&self) -> Result<Phase, MissionError> {
        let (ctx, p) = (self.ctx, self.p);
        let alt = p
            .altitude_m
            .ok_or_else(|| ctx.err(self.f("kind"), "a `takeoff` phase needs `altitude_m`"))?;
        Ok(Phase::Takeoff {
            altitude_m: positive(ctx, &self.f("altitude_m"), alt)?,
            climb_rate_m_s: positive(
                ctx,
                &self.f("climb_rate_m_s"),
                p.climb_rate_m_s.unwrap_or(TAKEOFF_RATE_M_S),
            )?,
        })
    }

    fn transition(&self, params: &TransitionParams) -> Result<Phase, MissionError> {
        let (ctx, p) = (self.ctx, self.p);
        let toward_ned = match p.toward_ned {
            Some(t) => {
                let v = finite3(ctx, &self.f("toward_ned"), t)?;
                above_ground(ctx, &self.f("toward_ned"), &v)?;
                Some(v)
            }
            None => None,
        };
        let field = self.f("reverse_at_pitch_deg");
        let rev = finite(
            ctx,
            &field,
            p.reverse_at_pitch_deg
                .unwrap_or(params.reverse_at_pitch_deg),
        )?;
        let range = crate::autopilot::transition::REVERSE_AT_PITCH_RANGE_DEG;
        if !range.contains(&rev) {
            return Err(ctx.err(
                field,
                format!(
                    "must be within {}..{} deg, got {rev}",
                    range.start(),
                    range.end()
                ),
            ));
        }
        self.needs(
            !self.fixed_wing_ok,
            "VTOL flight before it (this is already fixed-wing flight)",
        )?;
        Ok(Phase::Transition {
            strategy: p.strategy.unwrap_or_default(),
            toward_ned,
            airspeed_m_s: self.airspeed(&self.f("airspeed_m_s"), p.airspeed_m_s)?,
            reverse_at_pitch_deg: rev,
        })
    }

    /// The phase's waypoints (`fw`: a fixed-wing phase's).
    fn waypoints(&self, fw: bool) -> Result<Vec<Waypoint>, MissionError> {
        if self.p.waypoints.is_empty() {
            self.needs(false, "at least one waypoint")?;
        }
        self.p
            .waypoints
            .iter()
            .enumerate()
            .map(|(j, w)| self.waypoint(j, w, fw))
            .collect()
    }

    fn waypoint(&self, j: usize, w: &WaypointSpec, fw: bool) -> Result<Waypoint, MissionError> {
        let ctx = self.ctx;
        let g = |n: &str| format!("phases[{}].waypoints[{j}].{n}", self.i);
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
        let misplaced = [
            (
                fw && w.hold_s.is_some(),
                "hold_s",
                "a fixed-wing aircraft cannot hold at a waypoint",
            ),
            (
                fw && w.heading_deg.is_some(),
                "heading_deg",
                "fixed-wing waypoints set no heading (the bearing follows the leg)",
            ),
            (
                !fw && w.airspeed_m_s.is_some(),
                "airspeed_m_s",
                "VTOL waypoints take no airspeed (use the phase's speed_m_s)",
            ),
        ];
        if let Some((_, n, why)) = misplaced.iter().find(|m| m.0) {
            return Err(ctx.err(g(n), *why));
        }
        let heading = match w.heading_deg {
            Some(h) => Some(finite(ctx, &g("heading_deg"), h)?.to_radians()),
            None => None,
        };
        let airspeed_m_s = match w.airspeed_m_s {
            Some(v) => Some(self.airspeed(&g("airspeed_m_s"), Some(v))?),
            None => None,
        };
        if fw && -p_ned.z < FW_MIN_ALTITUDE_M {
            return Err(ctx.err(
                g("position_ned"),
                format!(
                    "fixed-wing waypoints must be ≥ {FW_MIN_ALTITUDE_M} m above the ground, got {} m",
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
    }

    fn setpoints(&self) -> Result<Phase, MissionError> {
        let (ctx, p) = (self.ctx, self.p);
        let d = p
            .duration_s
            .ok_or_else(|| ctx.err(self.f("kind"), "a `setpoints` phase needs `duration_s`"))?;
        let d = positive(ctx, &self.f("duration_s"), d)?;
        if p.steps.is_empty() {
            self.needs(false, "at least one of [[phases.steps]]")?;
        }
        let mut prev = f64::NEG_INFINITY;
        for (j, s) in p.steps.iter().enumerate() {
            self.step(j, s, prev, d)?;
            prev = s.t_s;
        }
        Ok(Phase::Setpoints {
            duration_s: d,
            steps: p.steps.clone(),
        })
    }

    /// One timed step of a `setpoints` phase of length `d` after one at `prev`.
    fn step(&self, j: usize, s: &SetpointStep, prev: f64, d: f64) -> Result<(), MissionError> {
        let ctx = self.ctx;
        let g = |n: &str| format!("phases[{}].steps[{j}].{n}", self.i);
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
        let fw = self.fixed_wing_ok;
        let given = [
            ("position_ned", s.position_ned.is_some(), false),
            ("heading_deg", s.heading_deg.is_some(), false),
            ("altitude_m", s.altitude_m.is_some(), true),
            ("airspeed_m_s", s.airspeed_m_s.is_some(), true),
            ("bearing_deg", s.bearing_deg.is_some(), true),
        ];
        if !given.iter().any(|g| g.1) {
            let what = if fw {
                "`altitude_m`, `airspeed_m_s` or `bearing_deg`"
            } else {
                "`position_ned` or `heading_deg`"
            };
            return Err(ctx.err(
                format!("phases[{}].steps[{j}]", self.i),
                format!("sets nothing: give {what}"),
            ));
        }
        if let Some((n, _, fw_only)) = given.iter().find(|(_, is, fw_only)| *is && *fw_only != fw) {
            let msg = if *fw_only {
                "is a fixed-wing setpoint; before a `transition` (VTOL flight) a step takes `position_ned` and `heading_deg`"
            } else {
                "is a VTOL setpoint; in fixed-wing flight a step takes `altitude_m`, `airspeed_m_s` and `bearing_deg`"
            };
            return Err(ctx.err(g(n), msg));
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
                return Err(ctx.err(g("altitude_m"), format!("is below the ground ({a} m)")));
            }
        }
        if s.airspeed_m_s.is_some() {
            self.airspeed(&g("airspeed_m_s"), s.airspeed_m_s)?;
        }
        Ok(())
    }
}
