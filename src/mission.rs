//! Mission files: the TOML schema, its validation, and the resolved plan
//! the simulation flies.
//!
//! A mission is either a sequence of closed-loop `[[phases]]` or an
//! open-loop `[[actuators]]` table (model validation, no controller). The
//! field-by-field reference is `missions/README.md`. Every error names the
//! file, line and column, the field and the reason.

use crate::dynamics::State;
use crate::frames::{q_nose_down, quat_from_euler, quat_from_vertical, Euler, VerticalEuler};
use crate::params::{Airframe, Timing};
use crate::rotors::Actuators;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::fmt;
use std::path::Path;

/// A mission error with its location.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionError {
    pub file: String,
    /// 1-based line and column, when the error can be located.
    pub line: Option<usize>,
    pub col: Option<usize>,
    /// Dotted path of the offending field, e.g. `phases[1].waypoints[0].hold_s`.
    pub field: Option<String>,
    pub message: String,
}

impl fmt::Display for MissionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let (Some(l), Some(c)) = (self.line, self.col) {
            write!(f, ":{l}:{c}")?;
        }
        write!(f, ": ")?;
        if let Some(field) = &self.field {
            write!(f, "`{field}`: ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for MissionError {}

/// Which VTOL gain set to fly with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GainSet {
    /// This project's pole-placement design (default).
    #[default]
    Tuned,
    /// The authors' gains (limit-cycles in θ_v).
    Published,
}

impl GainSet {
    pub fn name(self) -> &'static str {
        match self {
            GainSet::Tuned => "tuned",
            GainSet::Published => "published",
        }
    }
}

/// `[controller]`: gain set and overrides.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    #[serde(default)]
    pub gains: GainSet,
    /// Overrides of individual VTOL loops, e.g. `[controller.vtol.theta_v]`.
    #[serde(default)]
    pub vtol: Option<toml::Table>,
    /// Overrides of individual fixed-wing loops.
    #[serde(default)]
    pub fixed_wing: Option<toml::Table>,
    /// Overrides of the transition parameters (`transition::TransitionParams`);
    /// a transition phase's own keys win over them.
    #[serde(default)]
    pub transition: Option<toml::Table>,
}

/// `[wind]`: a constant wind.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Wind velocity (m/s, NED): the direction the air moves *to*.
    #[serde(default)]
    pub velocity_ned: [f64; 3],
}

/// Initial condition kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialKind {
    /// At rest on the ground, nose down, at `position_ned` (z = 0).
    Ground,
    /// Hovering nose down at `position_ned` with the hover throttle.
    Hover,
    /// Trimmed level flight at `airspeed_m_s` and `heading_deg`.
    Level,
    /// A full state: position, body velocity, attitude, body rates.
    State,
}

/// `[initial]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Defaults to `state` when any state field is given, else `ground`.
    pub kind: Option<InitialKind>,
    /// m, NED.
    pub position_ned: Option<[f64; 3]>,
    /// m/s, body axes.
    pub velocity_body: Option<[f64; 3]>,
    /// Scalar first, body → NED.
    pub quaternion: Option<[f64; 4]>,
    /// 3-2-1 Euler angles [roll, pitch, yaw] in degrees.
    pub euler_deg: Option<[f64; 3]>,
    /// rad/s, body axes.
    pub rates_body: Option<[f64; 3]>,
    /// Heading (deg from north) for `hover` and `level`.
    pub heading_deg: Option<f64>,
    /// Airspeed (m/s) for `level`.
    pub airspeed_m_s: Option<f64>,
}

/// One open-loop actuator entry: held from `t` until the next entry.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorEntry {
    /// s.
    pub t: f64,
    pub delta_r: f64,
    pub delta_l: f64,
    /// rad.
    pub lambda_r: f64,
    /// rad.
    pub lambda_l: f64,
}

/// Phase kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseKind {
    Takeoff,
    Setpoints,
    Vtol,
    Transition,
    FixedWing,
    BackTransition,
    Land,
}

impl PhaseKind {
    pub fn name(self) -> &'static str {
        match self {
            PhaseKind::Takeoff => "takeoff",
            PhaseKind::Setpoints => "setpoints",
            PhaseKind::Vtol => "vtol",
            PhaseKind::Transition => "transition",
            PhaseKind::FixedWing => "fixed_wing",
            PhaseKind::BackTransition => "back_transition",
            PhaseKind::Land => "land",
        }
    }
}

/// Transition strategies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TransitionStrategy {
    /// Switch straight to the fixed-wing loops at fixed-wing throttle.
    Paper,
    /// Rotate the nose up with the thrust still reversed, reverse near
    /// level (this project's default).
    #[default]
    PitchUp,
}

/// A timed setpoint: fields left out keep their previous value.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetpointStep {
    /// s from the phase start.
    pub t_s: f64,
    /// m, NED (VTOL).
    pub position_ned: Option<[f64; 3]>,
    /// Hover heading (deg from north).
    pub heading_deg: Option<f64>,
    /// m above the ground (fixed wing).
    pub altitude_m: Option<f64>,
    /// m/s (fixed wing).
    pub airspeed_m_s: Option<f64>,
    /// deg from north (fixed wing).
    pub bearing_deg: Option<f64>,
}

/// A waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSpec {
    /// m, NED.
    pub position_ned: [f64; 3],
    /// Reached when closer than this (m).
    pub acceptance_radius_m: Option<f64>,
    /// Time to stay within the radius before moving on (s), VTOL.
    pub hold_s: Option<f64>,
    /// Hover heading while flying to it (deg from north), VTOL.
    pub heading_deg: Option<f64>,
    /// Airspeed on the leg to it (m/s), fixed wing.
    pub airspeed_m_s: Option<f64>,
}

/// `[[phases]]` as written; `Phase` is the checked form.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    pub kind: PhaseKind,
    pub name: Option<String>,
    /// takeoff: target altitude (m above ground).
    pub altitude_m: Option<f64>,
    /// takeoff/land: vertical speed (m/s).
    pub climb_rate_m_s: Option<f64>,
    /// setpoints: phase length (s).
    pub duration_s: Option<f64>,
    /// Give up on this phase after this long (s).
    pub timeout_s: Option<f64>,
    /// vtol: speed of the moving reference along a leg (m/s).
    pub speed_m_s: Option<f64>,
    #[serde(default)]
    pub steps: Vec<SetpointStep>,
    #[serde(default)]
    pub waypoints: Vec<WaypointSpec>,
    /// transition: strategy.
    pub strategy: Option<TransitionStrategy>,
    /// transition: fly toward this point (m, NED).
    pub toward_ned: Option<[f64; 3]>,
    /// transition/fixed_wing: airspeed (m/s).
    pub airspeed_m_s: Option<f64>,
    /// transition (pitch_up): pitch at which thrust is reversed (deg).
    pub reverse_at_pitch_deg: Option<f64>,
}

/// The mission file as written.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSpec {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Flight time cap (s); required for open-loop runs.
    pub duration: Option<f64>,
    /// Seeds every random process (none are on by default): same mission,
    /// same seed, same flight.
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub initial: InitialSpec,
    /// Airframe overrides: any field of `params::Airframe`.
    pub airframe: Option<toml::Table>,
    #[serde(default)]
    pub controller: ControllerSpec,
    #[serde(default)]
    pub timing: Timing,
    #[serde(default)]
    pub wind: WindSpec,
    #[serde(default)]
    pub actuators: Vec<ActuatorEntry>,
    #[serde(default)]
    pub phases: Vec<PhaseSpec>,
    /// Timed live setpoint changes (written by `--record-script`).
    #[serde(default)]
    pub inputs: Vec<InputSpec>,
}

/// Input commands, as `command = "..."` in `[[inputs]]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputKind {
    Move,
    Turn,
    Altitude,
    Airspeed,
    Transition,
    BackTransition,
    Land,
}

/// One `[[inputs]]` entry: a live setpoint change at time `t` (s).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputSpec {
    pub t: f64,
    pub command: InputKind,
    pub north_m: Option<f64>,
    pub east_m: Option<f64>,
    pub up_m: Option<f64>,
    pub delta_deg: Option<f64>,
    pub delta_m: Option<f64>,
    pub delta_m_s: Option<f64>,
}

/// A checked input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedInput {
    pub t: f64,
    pub command: crate::sim::SetpointCommand,
}

/// A VTOL waypoint, checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    pub p_ned: Vector3<f64>,
    pub acceptance_radius_m: f64,
    pub hold_s: f64,
    /// rad.
    pub heading: Option<f64>,
    pub airspeed_m_s: Option<f64>,
}

/// A checked phase.
#[derive(Debug, Clone, PartialEq)]
pub enum Phase {
    Takeoff {
        altitude_m: f64,
        climb_rate_m_s: f64,
    },
    Setpoints {
        duration_s: f64,
        steps: Vec<SetpointStep>,
    },
    Vtol {
        waypoints: Vec<Waypoint>,
        speed_m_s: f64,
    },
    Transition {
        strategy: TransitionStrategy,
        toward_ned: Option<Vector3<f64>>,
        airspeed_m_s: f64,
        reverse_at_pitch_deg: f64,
    },
    FixedWing {
        waypoints: Vec<Waypoint>,
        airspeed_m_s: f64,
    },
    BackTransition,
    Land {
        climb_rate_m_s: f64,
    },
}

/// A checked phase with its display name and time limit.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPhase {
    pub name: String,
    pub kind: PhaseKind,
    pub phase: Phase,
    pub timeout_s: Option<f64>,
}

/// The resolved initial condition.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialCondition {
    pub state: State,
    pub on_ground: bool,
    /// Actuator positions at t = 0 (hover or trim throttle).
    pub actuators: Actuators,
    /// Starts in trimmed level flight: the fixed-wing loops fly from t = 0.
    pub kind_level: bool,
}

/// A mission ready to fly.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    pub name: String,
    pub description: String,
    pub source: String,
    pub duration_s: Option<f64>,
    pub seed: u64,
    pub airframe: Airframe,
    pub gains: GainSet,
    pub vtol_overrides: Option<toml::Table>,
    pub fixed_wing_overrides: Option<toml::Table>,
    /// `[controller.transition]`, checked against `TransitionParams`.
    pub transition_overrides: Option<toml::Table>,
    pub timing: Timing,
    pub wind_ned: Vector3<f64>,
    pub initial: InitialCondition,
    pub open_loop: Vec<ActuatorEntry>,
    pub phases: Vec<PlannedPhase>,
    pub inputs: Vec<TimedInput>,
}

/// Default VTOL acceptance radius (m).
pub const VTOL_ACCEPTANCE_M: f64 = 1.0;
/// Default fixed-wing acceptance radius (m).
pub const FW_ACCEPTANCE_M: f64 = 30.0;
/// Default cruise airspeed (m/s), paper §5.1.2.
pub const CRUISE_M_S: f64 = 15.0;

struct Ctx<'a> {
    file: &'a str,
    src: &'a str,
}

impl Ctx<'_> {
    fn err(&self, field: impl Into<String>, message: impl Into<String>) -> MissionError {
        let field = field.into();
        // A field that is missing altogether is reported at the top.
        let (line, col) = locate(self.src, &field).unwrap_or((1, 1));
        let (line, col) = (Some(line), Some(col));
        MissionError {
            file: self.file.to_string(),
            line,
            col,
            field: Some(field),
            message: message.into(),
        }
    }

    /// An error from a validator whose message starts with the dotted path
    /// of the field (`airframe.mass_kg must be …`): located at that field
    /// when it is under `table`, else at `table`.
    fn err_at_path(&self, table: &str, message: String) -> MissionError {
        let (head, rest) = message.split_once(' ').unwrap_or((&message, ""));
        let head = head.trim_end_matches(':');
        let is_path = head.starts_with(&format!("{table}."))
            && head
                .chars()
                .all(|c| c.is_alphanumeric() || c == '_' || c == '.');
        if is_path && !rest.is_empty() {
            self.err(head, rest.trim_start())
        } else {
            let stripped = message
                .strip_prefix(&format!("{table}: "))
                .unwrap_or(&message)
                .to_string();
            self.err(table, stripped)
        }
    }
}

/// The dotted path (`phases[1].waypoints[0].hold_s`) of the key or value
/// at byte `offset`, from the spanned parse tree.
pub fn field_at(src: &str, offset: usize) -> Option<String> {
    use toml::de::{DeTable, DeValue};
    fn in_span(span: &std::ops::Range<usize>, o: usize) -> bool {
        span.start <= o && (o < span.end || span.start == span.end && o == span.start)
    }
    fn walk_value(v: &toml::Spanned<DeValue>, o: usize, path: &mut String) {
        match v.get_ref() {
            DeValue::Table(t) => walk_table(t, o, path),
            DeValue::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    if in_span(&e.span(), o) || contains_deep(e, o) {
                        path.push_str(&format!("[{i}]"));
                        walk_value(e, o, path);
                        return;
                    }
                }
            }
            _ => {}
        }
    }
    fn walk_table(t: &DeTable, o: usize, path: &mut String) {
        for (k, v) in t.iter() {
            let hit_key = in_span(&k.span(), o);
            if hit_key || in_span(&v.span(), o) || contains_deep(v, o) {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k.get_ref());
                if !hit_key {
                    walk_value(v, o, path);
                }
                return;
            }
        }
    }
    // Tables and arrays of tables have spans that may not cover their
    // contents (a `[header]` and its keys): look inside.
    fn contains_deep(v: &toml::Spanned<DeValue>, o: usize) -> bool {
        match v.get_ref() {
            DeValue::Table(t) => t.iter().any(|(k, v)| {
                in_span(&k.span(), o) || in_span(&v.span(), o) || contains_deep(v, o)
            }),
            DeValue::Array(a) => a
                .iter()
                .any(|e| in_span(&e.span(), o) || contains_deep(e, o)),
            _ => false,
        }
    }
    let root = DeTable::parse(src).ok()?;
    let mut path = String::new();
    walk_table(root.get_ref(), offset, &mut path);
    (!path.is_empty()).then_some(path)
}

/// Backticked words of a serde message, in order.
fn backticked(msg: &str) -> Vec<&str> {
    msg.split('`').skip(1).step_by(2).collect()
}

/// Rewords serde's messages: unknown keys and variants name the nearest
/// valid one.
fn explain_serde(msg: &str) -> String {
    let msg = msg.trim();
    for (prefix, what) in [("unknown field `", "key"), ("unknown variant `", "value")] {
        if msg.starts_with(prefix) {
            let words = backticked(msg);
            let (bad, known) = (words[0], &words[1..]);
            let valid = if known.is_empty() {
                "no keys are allowed here".to_string()
            } else {
                format!(
                    "valid {what}s: {}",
                    known
                        .iter()
                        .map(|k| format!("`{k}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            return format!("unknown {what} `{bad}`{} ({valid})", suggest(bad, known));
        }
    }
    msg.replace("expected f64", "expected a number")
        .replace("expected u64", "expected a whole number ≥ 0")
}

/// `[airframe]` overrides: every key a known parameter, every value a
/// finite number.
fn check_airframe_keys(ctx: &Ctx, over: &toml::Table) -> Result<(), MissionError> {
    let defaults = toml::Table::try_from(Airframe::default())
        .map_err(|e| ctx.err("airframe", e.to_string()))?;
    let known: Vec<&str> = defaults.keys().map(|s| s.as_str()).collect();
    for (k, v) in over {
        let field = format!("airframe.{k}");
        if !defaults.contains_key(k) {
            return Err(ctx.err(
                field,
                format!("unknown airframe parameter `{k}`{}", suggest(k, &known)),
            ));
        }
        let x = match v {
            toml::Value::Float(x) => *x,
            toml::Value::Integer(i) => *i as f64,
            other => {
                return Err(ctx.err(
                    field,
                    format!("must be a number, got a {}", other.type_str()),
                ))
            }
        };
        finite(ctx, &field, x)?;
    }
    Ok(())
}

/// 1-based line and column of a byte offset.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let before = &src[..offset.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Finds the source position of a dotted field path (`a.b[2].c`) by
/// walking the spanned parse tree; falls back to the deepest parent found.
pub fn locate(src: &str, path: &str) -> Option<(usize, usize)> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(src).ok()?;
    let mut best = None;
    let mut table: Option<&DeTable> = Some(root.get_ref());
    let mut value: Option<&toml::Spanned<DeValue>> = None;
    for part in path.split('.') {
        let (key, indices) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        let t = match (table, value.map(|v| v.get_ref())) {
            (Some(t), _) => t,
            (None, Some(DeValue::Table(t))) => t,
            _ => break,
        };
        let Some((k, v)) = t.iter().find(|(k, _)| k.get_ref().as_ref() == key) else {
            break;
        };
        best = Some(k.span().start);
        let mut cur = v;
        for idx in indices.split(['[', ']']).filter(|s| !s.is_empty()) {
            let Ok(i) = idx.parse::<usize>() else { break };
            match cur.get_ref() {
                DeValue::Array(a) if i < a.len() => {
                    cur = &a[i];
                    best = Some(cur.span().start);
                }
                _ => break,
            }
        }
        table = None;
        value = Some(cur);
    }
    best.map(|o| line_col(src, o))
}

fn finite(ctx: &Ctx, field: &str, v: f64) -> Result<f64, MissionError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ctx.err(field, format!("must be a finite number, got {v}")))
    }
}

fn finite3(ctx: &Ctx, field: &str, v: [f64; 3]) -> Result<Vector3<f64>, MissionError> {
    for x in v {
        finite(ctx, field, x)?;
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

fn positive(ctx: &Ctx, field: &str, v: f64) -> Result<f64, MissionError> {
    finite(ctx, field, v)?;
    if v <= 0.0 {
        return Err(ctx.err(field, format!("must be > 0, got {v}")));
    }
    Ok(v)
}

fn above_ground(ctx: &Ctx, field: &str, p: &Vector3<f64>) -> Result<(), MissionError> {
    if p.z > 0.0 {
        return Err(ctx.err(
            field,
            format!("is below the ground (z = {} m; NED z must be ≤ 0)", p.z),
        ));
    }
    Ok(())
}

impl Mission {
    /// Reads and checks a mission file.
    pub fn load(path: &Path) -> Result<Mission, MissionError> {
        Self::load_with(path, None)
    }

    /// Reads and checks a mission file over an `--airframe` base table.
    pub fn load_with(
        path: &Path,
        airframe_base: Option<&toml::Table>,
    ) -> Result<Mission, MissionError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| MissionError {
            file: file.clone(),
            line: None,
            col: None,
            field: None,
            message: format!("cannot read: {e}"),
        })?;
        let src = String::from_utf8(bytes).map_err(|e| {
            let (line, col) = line_col(
                &String::from_utf8_lossy(e.as_bytes()),
                e.utf8_error().valid_up_to(),
            );
            MissionError {
                file: file.clone(),
                line: Some(line),
                col: Some(col),
                field: None,
                message: "is not valid UTF-8".into(),
            }
        })?;
        Self::from_toml(&src, &file, airframe_base)
    }

    /// Parses and checks mission text. `airframe_base` (from `--airframe`)
    /// sits between the built-in defaults and the mission's `[airframe]`.
    pub fn from_toml(
        src: &str,
        file: &str,
        airframe_base: Option<&toml::Table>,
    ) -> Result<Mission, MissionError> {
        let spec: MissionSpec = toml::from_str(src).map_err(|e| {
            let (line, col) = e.span().map_or((None, None), |s| {
                let (l, c) = line_col(src, s.start);
                (Some(l), Some(c))
            });
            let field = e.span().and_then(|s| field_at(src, s.start));
            MissionError {
                file: file.to_string(),
                line,
                col,
                field,
                message: explain_serde(e.message()),
            }
        })?;
        let ctx = Ctx { file, src };
        Self::check(spec, &ctx, airframe_base)
    }

    fn check(
        spec: MissionSpec,
        ctx: &Ctx,
        airframe_base: Option<&toml::Table>,
    ) -> Result<Mission, MissionError> {
        if let Some(over) = &spec.airframe {
            check_airframe_keys(ctx, over)?;
        }
        let airframe = merge_airframe(airframe_base, spec.airframe.as_ref())
            .map_err(|m| ctx.err_at_path("airframe", m))?;
        airframe
            .validate()
            .map_err(|m| ctx.err_at_path("airframe", m))?;
        spec.timing
            .substeps()
            .map_err(|m| ctx.err_at_path("timing", m))?;
        let duration_s = match spec.duration {
            Some(d) => Some(positive(ctx, "duration", d)?),
            None => None,
        };
        let wind_ned = finite3(ctx, "wind.velocity_ned", spec.wind.velocity_ned)?;
        let initial = resolve_initial(ctx, &spec.initial, &airframe)?;

        if !spec.actuators.is_empty() && !spec.phases.is_empty() {
            return Err(ctx.err(
                "actuators",
                "an open-loop mission cannot also have [[phases]]",
            ));
        }
        let mut prev_t = f64::NEG_INFINITY;
        for (i, a) in spec.actuators.iter().enumerate() {
            let f = |n: &str| format!("actuators[{i}].{n}");
            finite(ctx, &f("t"), a.t)?;
            if a.t < 0.0 || a.t <= prev_t {
                return Err(ctx.err(
                    f("t"),
                    format!(
                        "times must start at ≥ 0 and increase, got {} after {}",
                        a.t, prev_t
                    ),
                ));
            }
            prev_t = a.t;
            for (n, v) in [("delta_r", a.delta_r), ("delta_l", a.delta_l)] {
                finite(ctx, &f(n), v)?;
                if v.abs() > 1.0 {
                    return Err(ctx.err(f(n), format!("throttle must be within [-1, 1], got {v}")));
                }
            }
            for (n, v) in [("lambda_r", a.lambda_r), ("lambda_l", a.lambda_l)] {
                finite(ctx, &f(n), v)?;
                if v.abs() > airframe.tilt_limit_rad {
                    return Err(ctx.err(
                        f(n),
                        format!(
                            "tilt must be within ±{} rad (servo range), got {v}",
                            airframe.tilt_limit_rad
                        ),
                    ));
                }
            }
        }
        if !spec.actuators.is_empty() && duration_s.is_none() {
            return Err(ctx.err(
                "duration",
                "an open-loop mission needs a top-level `duration` (s)",
            ));
        }
        if spec.actuators.is_empty() && spec.phases.is_empty() {
            return Err(ctx.err(
                "phases",
                "the mission has no [[phases]] (and no open-loop [[actuators]])",
            ));
        }
        let mut phases = Vec::new();
        // A level-flight start is already wing-borne.
        let mut fixed_wing_ok = initial.kind_level;
        for (i, p) in spec.phases.iter().enumerate() {
            let planned = check_phase(ctx, i, p, &airframe, fixed_wing_ok)?;
            match planned.kind {
                PhaseKind::Transition => fixed_wing_ok = true,
                PhaseKind::BackTransition => fixed_wing_ok = false,
                _ => {}
            }
            phases.push(planned);
        }
        if !spec.actuators.is_empty() && !spec.inputs.is_empty() {
            return Err(ctx.err(
                "inputs",
                "an open-loop mission takes no [[inputs]] (no controller runs)",
            ));
        }
        let inputs = check_inputs(ctx, &spec.inputs, spec.timing.control_period_s, duration_s)?;
        if let Some(over) = &spec.controller.vtol {
            check_gain_overrides(
                ctx,
                "controller.vtol",
                over,
                Some(&vtol_loop_names(&airframe)),
            )?;
        }
        if let Some(over) = &spec.controller.fixed_wing {
            check_gain_overrides(
                ctx,
                "controller.fixed_wing",
                over,
                fixed_wing_names(&airframe).as_ref(),
            )?;
        }
        if let Some(over) = &spec.controller.transition {
            transition_params(over).map_err(|(field, m)| ctx.err(field, m))?;
        }
        let mission = Mission {
            inputs,
            name: spec.name,
            description: spec.description,
            source: ctx.file.to_string(),
            duration_s,
            seed: spec.seed,
            airframe,
            gains: spec.controller.gains,
            vtol_overrides: spec.controller.vtol,
            fixed_wing_overrides: spec.controller.fixed_wing,
            transition_overrides: spec.controller.transition,
            timing: spec.timing,
            wind_ned,
            initial,
            open_loop: spec.actuators,
            phases,
        };
        if mission.vtol_overrides.is_some() {
            crate::sim::vtol_gains(&mission).map_err(|m| {
                ctx.err_at_path(
                    "controller.vtol",
                    m.replacen("vtol.", "controller.vtol.", 1),
                )
            })?;
        }
        Ok(mission)
    }
}

/// The transition parameters with `[controller.transition]` applied; an
/// error names the field (dotted path) and the reason.
pub fn transition_params(
    over: &toml::Table,
) -> Result<crate::transition::TransitionParams, (String, String)> {
    use crate::transition::TransitionParams;
    let at = |k: &str| format!("controller.transition.{k}");
    let mut table = toml::Table::try_from(TransitionParams::default())
        .map_err(|e| ("controller.transition".to_string(), e.to_string()))?;
    let known: Vec<String> = table.keys().cloned().collect();
    let known: Vec<&str> = known.iter().map(|s| s.as_str()).collect();
    for (k, v) in over {
        if k == "strategy" {
            // One place decides the strategy, so none is silently ignored.
            return Err((
                at(k),
                "set `strategy` on the `transition` phase, not in [controller.transition]".into(),
            ));
        }
        if !table.contains_key(k) {
            return Err((
                at(k),
                format!("unknown transition parameter `{k}`{}", suggest(k, &known)),
            ));
        }
        if let toml::Value::Float(x) = v {
            if !x.is_finite() {
                return Err((at(k), format!("must be a finite number, got {x}")));
            }
        }
        let v = match v {
            toml::Value::Integer(i) if k != "strategy" => toml::Value::Float(*i as f64),
            o => o.clone(),
        };
        // One key at a time, so a type error names its key.
        let mut one = table.clone();
        one.insert(k.clone(), v.clone());
        toml::Value::Table(one)
            .try_into::<TransitionParams>()
            .map_err(|e| (at(k), explain_serde(e.message())))?;
        table.insert(k.clone(), v);
    }
    let params: TransitionParams = toml::Value::Table(table).try_into().map_err(|e| {
        (
            "controller.transition".to_string(),
            explain_serde(e.message()),
        )
    })?;
    params.validate().map_err(|m| {
        let m = m.replacen("transition.", "controller.transition.", 1);
        match m.split_once(' ') {
            Some((field, rest)) if field.starts_with("controller.transition.") => {
                (field.to_string(), rest.to_string())
            }
            _ => ("controller.transition".to_string(), m),
        }
    })?;
    Ok(params)
}

/// Names a gain table accepts: loop → its keys (empty for a scalar).
type GainNames = Vec<(String, Vec<String>)>;

fn names_of(table: &toml::Table) -> GainNames {
    table
        .iter()
        .map(|(k, v)| match v {
            toml::Value::Table(t) => (k.clone(), t.keys().cloned().collect()),
            _ => (k.clone(), Vec::new()),
        })
        .collect()
}

fn pid_keys() -> Vec<String> {
    let t = toml::Table::try_from(crate::pid::PidGains::new(1.0, 0.0, 0.0, -1.0, 1.0))
        .unwrap_or_default();
    t.keys().cloned().collect()
}

fn vtol_loop_names(af: &Airframe) -> GainNames {
    let mut names = toml::Table::try_from(crate::vtol::VtolGains::tuned(af))
        .map(|t| names_of(&t))
        .unwrap_or_default();
    if !names.iter().any(|(k, _)| k == "heading") {
        names.push(("heading".into(), pid_keys()));
    }
    names
}

/// The fixed-wing gain names, or `None` (names not checked) when the
/// design cannot run on this airframe.
fn fixed_wing_names(af: &Airframe) -> Option<GainNames> {
    crate::fixed_wing::FixedWingGains::tuned(af)
        .ok()
        .and_then(|g| toml::Table::try_from(g).ok())
        .map(|t| names_of(&t))
}

/// `[controller.vtol]` / `[controller.fixed_wing]`: every loop and gain a
/// known name (nearest one suggested), every value a finite number.
fn check_gain_overrides(
    ctx: &Ctx,
    at: &str,
    over: &toml::Table,
    names: Option<&GainNames>,
) -> Result<(), MissionError> {
    for (loop_name, v) in over {
        let field = format!("{at}.{loop_name}");
        let known = names.and_then(|n| n.iter().find(|(k, _)| k == loop_name));
        if let (Some(n), None) = (names, known) {
            let all: Vec<&str> = n.iter().map(|(k, _)| k.as_str()).collect();
            return Err(ctx.err(
                field,
                format!(
                    "unknown loop or parameter `{loop_name}`{}",
                    suggest(loop_name, &all)
                ),
            ));
        }
        match v {
            toml::Value::Table(gains) => {
                if known.is_some_and(|(_, keys)| keys.is_empty()) {
                    return Err(ctx.err(field, "is a number, not a table of gains"));
                }
                for (k, g) in gains {
                    let gfield = format!("{field}.{k}");
                    if let Some((_, keys)) = known {
                        if !keys.iter().any(|x| x == k) {
                            let all: Vec<&str> = keys.iter().map(|s| s.as_str()).collect();
                            let valid: Vec<String> = all.iter().map(|k| format!("`{k}`")).collect();
                            return Err(ctx.err(
                                gfield,
                                format!(
                                    "unknown gain `{k}`{} (valid gains: {})",
                                    suggest(k, &all),
                                    valid.join(", ")
                                ),
                            ));
                        }
                    }
                    gain_value(ctx, &gfield, k, g)?;
                }
            }
            other => {
                if known.is_some_and(|(_, keys)| !keys.is_empty()) {
                    return Err(ctx.err(
                        &field,
                        format!(
                            "must be a table of gains (e.g. [{field}] kc = …), got a {}",
                            other.type_str()
                        ),
                    ));
                }
                gain_value(ctx, &field, loop_name, other)?;
            }
        }
    }
    Ok(())
}

fn gain_value(ctx: &Ctx, field: &str, key: &str, v: &toml::Value) -> Result<(), MissionError> {
    match v {
        toml::Value::Boolean(_) => Ok(()),
        toml::Value::Integer(_) => Ok(()),
        // An infinite integral time means no integral.
        toml::Value::Float(x) if key == "ti" && x.is_infinite() && *x > 0.0 => Ok(()),
        toml::Value::Float(x) => finite(ctx, field, *x).map(|_| ()),
        other => Err(ctx.err(
            field,
            format!("must be a number, got a {}", other.type_str()),
        )),
    }
}

/// Built-in defaults ← `base` ← `overrides`, then checked by serde (unknown
/// keys rejected).
pub fn merge_airframe(
    base: Option<&toml::Table>,
    overrides: Option<&toml::Table>,
) -> Result<Airframe, String> {
    let mut table = toml::Table::try_from(Airframe::default()).map_err(|e| e.to_string())?;
    for layer in [base, overrides].into_iter().flatten() {
        for (k, v) in layer {
            if !table.contains_key(k) {
                let known: Vec<&str> = table.keys().map(|s| s.as_str()).collect();
                return Err(format!(
                    "unknown airframe parameter `{k}`{}",
                    suggest(k, &known)
                ));
            }
            let v = match v {
                toml::Value::Integer(i) => toml::Value::Float(*i as f64),
                other => other.clone(),
            };
            table.insert(k.clone(), v);
        }
    }
    toml::Value::Table(table)
        .try_into::<Airframe>()
        .map_err(|e| e.message().trim().to_string())
}

/// ", did you mean `x`?" for the nearest known name, if close enough.
pub fn suggest(word: &str, known: &[&str]) -> String {
    known
        .iter()
        .map(|k| (strsim::jaro_winkler(word, k), k))
        .filter(|(s, _)| *s > 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(String::new(), |(_, k)| format!(", did you mean `{k}`?"))
}

fn resolve_initial(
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
    let h = af.hover_throttle();
    let hover_act = Actuators {
        delta_r: -h,
        delta_l: -h,
        lambda_r: 0.0,
        lambda_l: 0.0,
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
            Ok(InitialCondition {
                state: State {
                    p_ned: p,
                    v_body: Vector3::zeros(),
                    q: q.into_inner(),
                    w_body: Vector3::zeros(),
                },
                on_ground,
                actuators: if on_ground {
                    Actuators::default()
                } else {
                    hover_act
                },
                kind_level: false,
            })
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
            Ok(InitialCondition {
                state: State {
                    p_ned: p,
                    v_body,
                    q: q.into_inner(),
                    w_body,
                },
                on_ground,
                actuators: if on_ground {
                    Actuators::default()
                } else {
                    hover_act
                },
                kind_level: false,
            })
        }
    }
}

fn kind_name(k: InitialKind) -> &'static str {
    match k {
        InitialKind::Ground => "ground",
        InitialKind::Hover => "hover",
        InitialKind::Level => "level",
        InitialKind::State => "state",
    }
}

fn check_phase(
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

fn check_inputs(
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
