//! Errors located in the source: the line and column of a dotted field,
//! serde's messages explained, and value checks that name their field.

use super::*;

pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    pub(super) src: &'a str,
}

impl Ctx<'_> {
    pub(super) fn err(&self, field: impl Into<String>, message: impl Into<String>) -> MissionError {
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

    /// A parameter problem, located at its field.
    pub(super) fn problem(&self, p: crate::problem::Problem) -> MissionError {
        self.err(p.path, p.message)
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
pub(super) fn backticked(msg: &str) -> Vec<&str> {
    msg.split('`').skip(1).step_by(2).collect()
}

/// Rewords serde's messages: unknown keys and variants name the nearest
/// valid one.
pub(super) fn explain_serde(msg: &str) -> String {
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
/// finite number (an array of them where the parameter is per rotor).
/// `section` names the table in messages (`airframe`,
/// `controller.design_airframe`).
pub(super) fn check_airframe_keys(
    ctx: &Ctx,
    section: &str,
    over: &toml::Table,
) -> Result<(), MissionError> {
    let defaults =
        toml::Table::try_from(Airframe::default()).map_err(|e| ctx.err(section, e.to_string()))?;
    let known: Vec<&str> = defaults.keys().map(|s| s.as_str()).collect();
    for (k, v) in over {
        let field = format!("{section}.{k}");
        if !defaults.contains_key(k) {
            return Err(ctx.err(
                field,
                format!("unknown airframe parameter `{k}`{}", suggest(k, &known)),
            ));
        }
        if let (toml::Value::Array(xs), Some(toml::Value::Array(d))) = (v, defaults.get(k)) {
            if xs.len() != d.len() {
                return Err(ctx.err(
                    field,
                    format!("must have {} elements, got {}", d.len(), xs.len()),
                ));
            }
            for (i, x) in xs.iter().enumerate() {
                airframe_number(ctx, &format!("{field}[{i}]"), x)?;
            }
        } else {
            airframe_number(ctx, &field, v)?;
        }
    }
    Ok(())
}

/// The autopilot's airframe: `[controller.design_airframe]` laid over the
/// aircraft's (without the table, a clone: single flights fly the same
/// model they design on).
pub(super) fn design_airframe(
    ctx: &Ctx,
    spec: &super::spec::MissionSpec,
    opts: &super::LoadOptions,
    airframe: &Airframe,
) -> Result<Airframe, MissionError> {
    let Some(over) = &spec.controller.design_airframe else {
        return Ok(airframe.clone());
    };
    const AT: &str = "controller.design_airframe";
    check_airframe_keys(ctx, AT, over)?;
    let mut layer = spec.airframe.clone().unwrap_or_default();
    layer.extend(over.iter().map(|(k, v)| (k.clone(), v.clone())));
    let design =
        super::merge_airframe(opts.airframe_base, Some(&layer)).map_err(|p| ctx.problem(p))?;
    design.check(AT).map_err(|p| ctx.problem(p))?;
    Ok(design)
}

fn airframe_number(ctx: &Ctx, field: &str, v: &toml::Value) -> Result<(), MissionError> {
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
    finite(ctx, field, x).map(|_| ())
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

pub(super) fn finite(ctx: &Ctx, field: &str, v: f64) -> Result<f64, MissionError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ctx.err(field, format!("must be a finite number, got {v}")))
    }
}

pub(super) fn finite3(ctx: &Ctx, field: &str, v: [f64; 3]) -> Result<Vector3<f64>, MissionError> {
    for x in v {
        finite(ctx, field, x)?;
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

pub(super) fn positive(ctx: &Ctx, field: &str, v: f64) -> Result<f64, MissionError> {
    finite(ctx, field, v)?;
    if v <= 0.0 {
        return Err(ctx.err(field, format!("must be > 0, got {v}")));
    }
    Ok(v)
}

pub(super) fn above_ground(ctx: &Ctx, field: &str, p: &Vector3<f64>) -> Result<(), MissionError> {
    if p.z > 0.0 {
        return Err(ctx.err(
            field,
            format!("is below the ground (z = {} m; NED z must be ≤ 0)", p.z),
        ));
    }
    Ok(())
}
