//! The flight plan of a checked mission, as `vskye-viz check` prints it:
//! phases, waypoints, legs with their distances, and a rough duration.
//!
//! Durations are estimates from the references alone (climb rates, leg
//! speeds, holds, phase lengths) plus a fixed settling allowance per
//! waypoint; they do not fly the model. Transitions are counted as
//! [`TRANSITION_S`] each.

use crate::frames::vertical_from_quat;
use crate::mission::{Mission, Phase, PlannedPhase, SetpointStep, TransitionStrategy, Waypoint};
use nalgebra::Vector3;

mod describe;
pub use describe::describe;

/// Allowance for the aircraft to settle at a VTOL waypoint or altitude (s).
pub const SETTLE_S: f64 = 2.0;
/// Rough length of a transition or back-transition (s).
pub const TRANSITION_S: f64 = 5.0;

/// One straight leg of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    /// Where the leg starts (m, NED).
    pub from_ned: Vector3<f64>,
    /// Where it ends (m, NED).
    pub to_ned: Vector3<f64>,
    /// Its straight-line length (m).
    pub distance_m: f64,
    /// Rough time to fly it (s), holds included.
    pub duration_s: f64,
}

/// One phase of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanPhase {
    /// Index of the phase in the mission.
    pub index: usize,
    /// The phase's name.
    pub name: String,
    /// The phase's kind as the mission file spells it (`takeoff`, `vtol`, …).
    pub kind: &'static str,
    /// What it does, in one line.
    pub summary: String,
    /// The straight legs flown, in order.
    pub legs: Vec<Leg>,
    /// Extra lines (setpoint steps, notes).
    pub details: Vec<String>,
    /// Rough time the phase takes (s).
    pub duration_s: f64,
    /// Distance flown in it (m): its legs and its setpoint steps.
    pub distance_m: f64,
}

/// The whole plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The phases, in mission order (one for an open-loop run).
    pub phases: Vec<PlanPhase>,
    /// Rough total (s); for open-loop runs, the run's duration.
    pub duration_s: f64,
    /// Total distance flown (m).
    pub distance_m: f64,
}

fn fmt_ned(p: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", num(p.x), num(p.y), num(p.z))
}

/// A number with at most two decimals, no trailing zeros.
fn num(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

fn fmt_s(t: f64) -> String {
    if t >= 120.0 {
        format!(
            "{} min {:02} s",
            (t / 60.0).floor() as u64,
            (t % 60.0).round() as u64
        )
    } else {
        format!("{} s", num(t))
    }
}

fn fmt_m(d: f64) -> String {
    if d >= 1000.0 {
        format!("{:.2} km", d / 1000.0)
    } else {
        format!("{} m", num(d))
    }
}

fn deg(rad: f64) -> String {
    let d = rad.to_degrees().rem_euclid(360.0);
    format!("{}°", num(if (d - 360.0).abs() < 0.05 { 0.0 } else { d }))
}

impl Plan {
    /// Plans a checked mission.
    pub fn of(m: &Mission) -> Plan {
        if !m.open_loop.is_empty() {
            let d = m.duration_s.unwrap_or(0.0);
            let details = m
                .open_loop
                .iter()
                .map(|e| {
                    format!(
                        "t = {} s: δ_R {}, δ_L {}, λ_R {} rad, λ_L {} rad",
                        e.t, e.delta_r, e.delta_l, e.lambda_r, e.lambda_l
                    )
                })
                .collect();
            let phase = PlanPhase {
                index: 0,
                name: "open loop".into(),
                kind: "actuators",
                summary: format!(
                    "{} actuator settings held in turn, no controller",
                    m.open_loop.len()
                ),
                legs: Vec::new(),
                details,
                duration_s: d,
                distance_m: 0.0,
            };
            return Plan {
                phases: vec![phase],
                duration_s: d,
                distance_m: 0.0,
            };
        }
        let mut pos = m.initial.state.p_ned;
        let mut heading = start_heading(m);
        let mut phases = Vec::new();
        for (i, p) in m.phases.iter().enumerate() {
            phases.push(plan_phase(i, p, &mut pos, &mut heading));
        }
        let duration_s = phases.iter().map(|p| p.duration_s).sum();
        let distance_m = phases.iter().map(|p| p.distance_m).sum();
        Plan {
            phases,
            duration_s,
            distance_m,
        }
    }
}

/// Heading at the start: the yaw in wing-borne flight, the hover heading
/// φ_v when the nose points down.
fn start_heading(m: &Mission) -> f64 {
    let q = m.initial.state.attitude();
    let e = crate::frames::euler_from_quat(&q);
    if e.pitch > -std::f64::consts::FRAC_PI_4 {
        e.yaw
    } else {
        vertical_from_quat(&q).phi_v
    }
}

fn legs_through(
    pos: &mut Vector3<f64>,
    waypoints: &[Waypoint],
    speed: impl Fn(&Waypoint) -> f64,
    settle: f64,
) -> Vec<Leg> {
    waypoints
        .iter()
        .map(|w| {
            let d = (w.p_ned - *pos).norm();
            let leg = Leg {
                from_ned: *pos,
                to_ned: w.p_ned,
                distance_m: d,
                duration_s: d / speed(w) + w.hold_s + settle,
            };
            *pos = w.p_ned;
            leg
        })
        .collect()
}

/// The timed setpoint steps, one detail line each; moves `pos` and
/// `heading` along and returns the distance between the positions.
fn setpoint_steps(
    steps: &[SetpointStep],
    pos: &mut Vector3<f64>,
    heading: &mut f64,
    details: &mut Vec<String>,
) -> f64 {
    let mut moved = 0.0;
    for s in steps {
        let mut what = Vec::new();
        if let Some(pn) = s.position_ned {
            let pn = Vector3::from(pn);
            what.push(format!(
                "position {} ({} from the last)",
                fmt_ned(&pn),
                fmt_m((pn - *pos).norm())
            ));
            moved += (pn - *pos).norm();
            *pos = pn;
        }
        if let Some(h) = s.heading_deg {
            what.push(format!("heading {}", deg(h.to_radians())));
            *heading = h.to_radians();
        }
        if let Some(a) = s.altitude_m {
            what.push(format!("altitude {} m", num(a)));
            pos.z = -a;
        }
        if let Some(b) = s.bearing_deg {
            what.push(format!("bearing {}", deg(b.to_radians())));
        }
        if let Some(v) = s.airspeed_m_s {
            what.push(format!("airspeed {v} m/s"));
        }
        details.push(format!("t = {} s: {}", s.t_s, what.join(", ")));
    }
    moved
}

/// A transition's leg (about half the airspeed over [`TRANSITION_S`],
/// toward its target or along the heading) and its summary.
fn transition_leg(
    strategy: TransitionStrategy,
    toward_ned: Option<Vector3<f64>>,
    airspeed_m_s: f64,
    reverse_at_pitch_deg: f64,
    pos: &mut Vector3<f64>,
    heading: &mut f64,
) -> (Leg, String) {
    let dir = match toward_ned {
        Some(t) if (t - *pos).xy().norm() > 1e-9 => {
            let d = (t - *pos).xy().normalize();
            *heading = d.y.atan2(d.x);
            Vector3::new(d.x, d.y, 0.0)
        }
        _ => Vector3::new(heading.cos(), heading.sin(), 0.0),
    };
    // About half the airspeed on average over the transition.
    let d = 0.5 * airspeed_m_s * TRANSITION_S;
    let to = *pos + dir * d;
    let leg = Leg {
        from_ned: *pos,
        to_ned: to,
        distance_m: d,
        duration_s: TRANSITION_S,
    };
    *pos = to;
    let how = match strategy {
        TransitionStrategy::Paper => "paper strategy (fixed-wing loops at once)".to_string(),
        TransitionStrategy::PitchUp => {
            format!("pitch-up strategy, thrust reversed at {reverse_at_pitch_deg}°")
        }
    };
    let toward = toward_ned.map_or(format!("along the heading {}", deg(*heading)), |t| {
        format!("toward {}", fmt_ned(&t))
    });
    (
        leg,
        format!("to fixed wing at {airspeed_m_s} m/s {toward}, {how}"),
    )
}

/// A fixed-wing phase's legs, flown at each waypoint's airspeed or the
/// phase's; the heading ends along the last leg. Returns the legs and the
/// phase's summary and rough duration.
fn fixed_wing_legs(
    waypoints: &[Waypoint],
    airspeed_m_s: f64,
    pos: &mut Vector3<f64>,
    heading: &mut f64,
) -> (Vec<Leg>, (String, f64)) {
    let legs = legs_through(
        pos,
        waypoints,
        |w| w.airspeed_m_s.unwrap_or(airspeed_m_s),
        0.0,
    );
    if let Some(l) = legs.last() {
        let d = l.to_ned - l.from_ned;
        if d.xy().norm() > 1e-9 {
            *heading = d.y.atan2(d.x);
        }
    }
    let t = legs.iter().map(|l| l.duration_s).sum();
    let summary = (
        format!("{} waypoint(s) at {airspeed_m_s} m/s", waypoints.len()),
        t,
    );
    (legs, summary)
}

fn plan_phase(
    index: usize,
    p: &PlannedPhase,
    pos: &mut Vector3<f64>,
    heading: &mut f64,
) -> PlanPhase {
    let mut legs = Vec::new();
    let mut details = Vec::new();
    let mut setpoint_distance = 0.0;
    let (summary, duration_s) = match &p.phase {
        Phase::Takeoff {
            altitude_m,
            climb_rate_m_s,
        } => {
            let from = *pos;
            let to = Vector3::new(pos.x, pos.y, -altitude_m);
            let d = (to - from).norm();
            let t = d / climb_rate_m_s + SETTLE_S;
            legs.push(Leg {
                from_ned: from,
                to_ned: to,
                distance_m: d,
                duration_s: t,
            });
            *pos = to;
            (
                format!("climb to {} m at {} m/s", num(*altitude_m), climb_rate_m_s),
                t,
            )
        }
        Phase::Setpoints { duration_s, steps } => {
            setpoint_distance = setpoint_steps(steps, pos, heading, &mut details);
            (
                format!(
                    "{} timed setpoint step(s) over {}",
                    steps.len(),
                    fmt_s(*duration_s)
                ),
                *duration_s,
            )
        }
        Phase::Vtol {
            waypoints,
            speed_m_s,
        } => {
            legs = legs_through(pos, waypoints, |_| *speed_m_s, SETTLE_S);
            if let Some(h) = waypoints.iter().rev().find_map(|w| w.heading) {
                *heading = h;
            }
            let t = legs.iter().map(|l| l.duration_s).sum();
            (
                format!("{} waypoint(s) at {} m/s", waypoints.len(), speed_m_s),
                t,
            )
        }
        Phase::Transition {
            strategy,
            toward_ned,
            airspeed_m_s,
            reverse_at_pitch_deg,
        } => {
            let (leg, summary) = transition_leg(
                *strategy,
                *toward_ned,
                *airspeed_m_s,
                *reverse_at_pitch_deg,
                pos,
                heading,
            );
            legs.push(leg);
            (summary, TRANSITION_S)
        }
        Phase::FixedWing {
            waypoints,
            airspeed_m_s,
        } => {
            let (fw_legs, summary) = fixed_wing_legs(waypoints, *airspeed_m_s, pos, heading);
            legs = fw_legs;
            summary
        }
        Phase::BackTransition => ("back to hover".to_string(), TRANSITION_S),
        Phase::Land { climb_rate_m_s } => {
            let to = Vector3::new(pos.x, pos.y, 0.0);
            let d = -pos.z;
            let t = d / climb_rate_m_s + SETTLE_S;
            legs.push(Leg {
                from_ned: *pos,
                to_ned: to,
                distance_m: d,
                duration_s: t,
            });
            *pos = to;
            (format!("descend at {climb_rate_m_s} m/s and land"), t)
        }
    };
    if let Some(limit) = p.timeout_s {
        details.push(format!("gives up after {}", fmt_s(limit)));
    }
    let distance_m = legs.iter().map(|l| l.distance_m).sum::<f64>() + setpoint_distance;
    PlanPhase {
        index,
        name: p.name.clone(),
        kind: p.kind.name(),
        summary,
        legs,
        details,
        duration_s,
        distance_m,
    }
}
