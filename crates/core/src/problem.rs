//! One problem type and one validation convention for every parameter
//! table: `fn validate(&self, path: &str, out: &mut Problems)` pushes each
//! bad value under its dotted field path, so a mission can point at the key
//! in the file and a caller without a file can still name the field.
//!
//! [`check_fields!`](crate::check_fields) declares each field's range once, the name taken from
//! the field itself, so a renamed field cannot drift from its message.

use std::fmt;

/// A bad parameter: the dotted field path (`sensors.gyro.noise_density`)
/// and what is wrong with it (`must be a finite number > 0, got -1`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct Problem {
    /// Dotted path of the field, or of its table for a problem of several
    /// fields together.
    pub path: String,
    /// What is wrong, without the path.
    pub message: String,
}

impl Problem {
    /// A problem at `path`.
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            message: message.into(),
        }
    }

    /// The same problem with `prefix.` in front of its path (a table
    /// validated on its own, then placed in a mission).
    pub fn within(mut self, prefix: &str) -> Self {
        self.path = join(prefix, &self.path);
        self
    }
}

/// Every problem of a table, in the order the checks ran.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Problems(Vec<Problem>);

/// `path.name`, or `name` at the top.
pub fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

impl Problems {
    /// No problems yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records a problem at `path`.
    pub fn push(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.0.push(Problem::new(path, message));
    }

    /// True when every check passed.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// How many problems.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// The problems in order.
    pub fn iter(&self) -> std::slice::Iter<'_, Problem> {
        self.0.iter()
    }

    /// `Ok` when empty, else the first problem (the one a located error
    /// reports).
    pub fn into_result(self) -> Result<(), Problem> {
        match self.0.into_iter().next() {
            Some(p) => Err(p),
            None => Ok(()),
        }
    }

    /// Every problem of the nested table `t`, under `path`.
    pub fn table<T: Validate>(&mut self, path: &str, t: &T) {
        t.validate(path, self);
    }

    /// Unless `v` is a finite number > 0.
    pub fn positive(&mut self, path: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.push(path, format!("must be a finite number > 0, got {v}"));
        }
    }

    /// Unless `v` is a finite number ≥ 0.
    pub fn non_negative(&mut self, path: &str, v: f64) {
        if !(v.is_finite() && v >= 0.0) {
            self.push(path, format!("must be a finite number ≥ 0, got {v}"));
        }
    }

    /// Unless `v` is a finite number (the wording of a value that must be
    /// a number at all, as opposed to one within a range).
    pub fn finite_number(&mut self, path: &str, v: f64) {
        if !v.is_finite() {
            self.push(path, format!("must be a finite number, got {v}"));
        }
    }

    /// Unless `v` is finite.
    pub fn finite(&mut self, path: &str, v: f64) {
        if !v.is_finite() {
            self.push(path, format!("must be finite, got {v}"));
        }
    }

    /// Unless every component of `v` is finite.
    pub fn finite3(&mut self, path: &str, v: [f64; 3]) {
        if !v.iter().all(|x| x.is_finite()) {
            self.push(path, format!("must be finite, got {v:?}"));
        }
    }
}

impl std::ops::Index<usize> for Problems {
    type Output = Problem;
    fn index(&self, i: usize) -> &Problem {
        &self.0[i]
    }
}

impl IntoIterator for Problems {
    type Item = Problem;
    type IntoIter = std::vec::IntoIter<Problem>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}

impl<'a> IntoIterator for &'a Problems {
    type Item = &'a Problem;
    type IntoIter = std::slice::Iter<'a, Problem>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

impl fmt::Display for Problems {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{p}")?;
        }
        Ok(())
    }
}

/// A parameter table that checks its own values.
pub trait Validate {
    /// Pushes every bad value onto `out`, each under `path.field`.
    fn validate(&self, path: &str, out: &mut Problems);

    /// Every problem under `path`.
    fn problems(&self, path: &str) -> Problems {
        let mut out = Problems::new();
        self.validate(path, &mut out);
        out
    }

    /// The first problem under `path`, if any.
    fn check(&self, path: &str) -> Result<(), Problem> {
        let mut out = Problems::new();
        self.validate(path, &mut out);
        out.into_result()
    }
}

/// Checks fields by rule, each field named once:
/// `check_fields!(out, path, self; positive[a, b], non_negative[c])` runs
/// `out.positive(&join(path, "a"), self.a)` and so on, in the order given.
/// The rules are [`Problems`]' methods (`positive`, `non_negative`,
/// `finite_number`, `finite`, `finite3`); `table[t]` validates a nested
/// table `self.t` under `path.t`.
#[macro_export]
macro_rules! check_fields {
    ($out:expr, $path:expr, $s:ident; $($rule:ident [$($field:ident),+ $(,)?]),+ $(,)?) => {
        $($(
            $crate::check_fields!(@one $out, $path, $s, $rule, $field);
        )+)+
    };
    (@one $out:expr, $path:expr, $s:ident, table, $field:ident) => {
        $out.table(&$crate::problem::join($path, stringify!($field)), &$s.$field)
    };
    (@one $out:expr, $path:expr, $s:ident, $rule:ident, $field:ident) => {
        $out.$rule(&$crate::problem::join($path, stringify!($field)), $s.$field)
    };
}

/// One field against a condition of its value, the field named once:
/// `require!(out, path, self.max_lean_deg, |v| v < 80.0, "must be < 80, got {v}")`.
#[macro_export]
macro_rules! require {
    ($out:expr, $path:expr, $s:ident . $field:ident, |$v:ident| $ok:expr, $($msg:tt)+) => {{
        let $v = $s.$field;
        // NaN fails every comparison, so it fails the check.
        let ok: bool = $ok;
        if !ok {
            $out.push($crate::problem::join($path, stringify!($field)), format!($($msg)+));
        }
    }};
}

#[cfg(test)]
mod tests {
    use super::*;

    struct T {
        a: f64,
        b: f64,
        lean: f64,
    }

    impl Validate for T {
        fn validate(&self, path: &str, out: &mut Problems) {
            check_fields!(out, path, self; positive[a], non_negative[b]);
            require!(out, path, self.lean, |v| v < 80.0, "must be < 80, got {v}");
        }
    }

    #[test]
    fn fields_are_named_by_their_identifiers_in_order() {
        let t = T {
            a: 0.0,
            b: -1.0,
            lean: 90.0,
        };
        let mut out = Problems::new();
        t.validate("x", &mut out);
        let at: Vec<&str> = out.iter().map(|p| p.path.as_str()).collect();
        assert_eq!(at, ["x.a", "x.b", "x.lean"]);
        assert_eq!(out[2].message, "must be < 80, got 90");
        assert_eq!(
            t.check("").unwrap_err().to_string(),
            "a: must be a finite number > 0, got 0"
        );
        assert_eq!(out[0].clone().within("c").path, "c.x.a");
        let ok = T {
            a: 1.0,
            b: 0.0,
            lean: 0.0,
        };
        assert_eq!(ok.check("x"), Ok(()));
    }
}
