//! The plan as `vskye-viz check` prints it: the mission's setup (start,
//! air, gains, timing, sensors), then a line per phase and per leg.

use super::{deg, fmt_m, fmt_ned, fmt_s, num, start_heading, Plan, PlanPhase};
use crate::mission::{Mission, Phase};
use crate::sim::DEFAULT_CAP_S;
use std::fmt::Write;

/// The plan as `check` prints it.
pub fn describe(m: &Mission) -> String {
    let plan = Plan::of(m);
    let mut s = String::new();
    let name = if m.name.is_empty() {
        "(unnamed)"
    } else {
        &m.name
    };
    let _ = writeln!(s, "mission `{name}`");
    for line in m.description.trim().lines() {
        let _ = writeln!(s, "  | {}", line.trim_end());
    }
    describe_setup(&mut s, m);
    let _ = writeln!(s, "  phases:");
    for p in &plan.phases {
        describe_phase(&mut s, m, p);
    }
    if !m.inputs.is_empty() {
        let first = m.inputs.first().map_or(0.0, |i| i.t);
        let last = m.inputs.last().map_or(0.0, |i| i.t);
        let _ = writeln!(
            s,
            "  inputs: {} scripted setpoint change(s) from t = {first} s to {last} s",
            m.inputs.len()
        );
    }
    describe_faults(&mut s, m);
    let _ = writeln!(
        s,
        "  total: ≈ {}, {} flown",
        fmt_s(plan.duration_s),
        fmt_m(plan.distance_m)
    );
    if let Some(cap) = m.duration_s {
        if m.open_loop.is_empty() && cap < plan.duration_s {
            let _ = writeln!(
                s,
                "  note: the duration cap ({}) ends the flight before the plan does",
                fmt_s(cap)
            );
        }
    }
    s
}

/// The injected faults, one line each: when, for how long, what.
fn describe_faults(s: &mut String, m: &Mission) {
    if m.faults.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "  faults ({} injected, none detected yet):",
        m.faults.len()
    );
    for f in &m.faults {
        let until = match f.duration_s {
            Some(d) => format!("for {}", fmt_s(d)),
            None => "for good".to_string(),
        };
        let _ = writeln!(s, "    t = {} {until}: {}", fmt_s(f.t_s), f.info());
    }
}

/// Where and how the flight starts, the air, the gains (and what
/// overrides them), the timing and the sensors.
fn describe_setup(s: &mut String, m: &Mission) {
    let ic = &m.initial;
    let st = &ic.state;
    let start = if !m.open_loop.is_empty() {
        format!("at {}, open loop", fmt_ned(&st.p_ned))
    } else if ic.on_ground {
        format!("on the ground at {}", fmt_ned(&st.p_ned))
    } else if st.v_body.norm() > 1.0 {
        format!(
            "flying at {} ({} m/s)",
            fmt_ned(&st.p_ned),
            num(st.v_body.norm())
        )
    } else {
        format!(
            "in hover at {} (altitude {} m)",
            fmt_ned(&st.p_ned),
            num(-st.p_ned.z)
        )
    };
    let heading = start_heading(m);
    let _ = writeln!(s, "  start: {start}, heading {}", deg(heading));
    let w = m.wind_ned;
    if w.norm() == 0.0 {
        let _ = writeln!(s, "  wind: calm");
    } else {
        let from = (-w.y).atan2(-w.x);
        let _ = writeln!(
            s,
            "  wind: {} m/s from {} (velocity_ned {})",
            num(w.norm()),
            deg(from),
            fmt_ned(&w)
        );
    }
    let _ = writeln!(s, "  air: {}", m.wind.describe());
    let mut overrides = Vec::new();
    match crate::autopilot::gains::Gains::named(&m.design_airframe, m.gains.set) {
        Ok(named) => {
            let vtol = changed_loops(&named.vtol, &m.gains.vtol);
            if !vtol.is_empty() {
                overrides.push(format!("controller.vtol ({})", vtol.join(", ")));
            }
            if let (Ok(a), Ok(b)) = (&named.fixed_wing, &m.gains.fixed_wing) {
                let fw = changed_loops(a, b);
                if !fw.is_empty() {
                    overrides.push(format!("controller.fixed_wing ({})", fw.join(", ")));
                }
            }
        }
        Err(e) => overrides.push(format!(
            "controller.vtol (the {} set alone is invalid for this airframe: {e})",
            m.gains.set.name()
        )),
    }
    if m.airframe != crate::params::Airframe::default() {
        overrides.push("airframe".into());
    }
    if m.design_airframe != m.airframe {
        overrides.push("controller.design_airframe".into());
    }
    let _ = writeln!(
        s,
        "  gains: {}{}",
        m.gains.set.name(),
        if overrides.is_empty() {
            String::new()
        } else {
            format!("; overrides: {}", overrides.join(", "))
        }
    );
    let _ = writeln!(
        s,
        "  timing: control {} Hz, physics step {} ms; seed {}; duration cap {}",
        num(1.0 / m.timing.control_period_s),
        m.timing.physics_dt_s * 1e3,
        m.seed,
        m.duration_s
            .map_or(format!("none (default {})", fmt_s(DEFAULT_CAP_S)), fmt_s)
    );
    s.push_str(&m.sensors.describe());
    if m.sensors.enabled {
        s.push_str(&m.estimator.describe());
    }
}

/// A phase's line, then one per leg (with a waypoint's radius, hold,
/// heading and airspeed) and its details.
fn describe_phase(s: &mut String, m: &Mission, p: &PlanPhase) {
    let _ = writeln!(
        s,
        "  {:>3}. {} `{}`: {}  [≈ {}]",
        p.index,
        p.kind,
        p.name,
        p.summary,
        fmt_s(p.duration_s)
    );
    for (j, l) in p.legs.iter().enumerate() {
        let extra = match m.phases.get(p.index).map(|x| &x.phase) {
            Some(Phase::Vtol { waypoints, .. }) | Some(Phase::FixedWing { waypoints, .. }) => {
                let w = &waypoints[j];
                let mut e = format!(", within {} m", num(w.acceptance_radius_m));
                if w.hold_s > 0.0 {
                    let _ = write!(e, ", hold {}", fmt_s(w.hold_s));
                }
                if let Some(h) = w.heading {
                    let _ = write!(e, ", heading {}", deg(h));
                }
                if let Some(v) = w.airspeed_m_s {
                    let _ = write!(e, ", {v} m/s");
                }
                format!("waypoint {j} {}{e}", fmt_ned(&l.to_ned))
            }
            _ => format!("{} → {}", fmt_ned(&l.from_ned), fmt_ned(&l.to_ned)),
        };
        let _ = writeln!(
            s,
            "         {extra}: leg {}, ≈ {}",
            fmt_m(l.distance_m),
            fmt_s(l.duration_s)
        );
    }
    for d in &p.details {
        let _ = writeln!(s, "         {d}");
    }
}

/// The loops (top-level entries) in which two gain sets differ.
fn changed_loops<G: serde::Serialize>(base: &G, flown: &G) -> Vec<String> {
    let (Ok(a), Ok(b)) = (toml::Table::try_from(base), toml::Table::try_from(flown)) else {
        return Vec::new();
    };
    b.into_iter()
        .filter(|(k, v)| a.get(k) != Some(v))
        .map(|(k, _)| k)
        .collect()
}
