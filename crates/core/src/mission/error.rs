//! The mission loader's error: what is wrong, located at file:line:col
//! and the dotted field, so a user finds it in the file they wrote.

use super::located::line_col;
use std::fmt;

/// A mission error with its location.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionError {
    /// The mission file's path, as given.
    pub file: String,
    /// 1-based line, when the error can be located.
    pub line: Option<usize>,
    /// 1-based column, when the error can be located.
    pub col: Option<usize>,
    /// Dotted path of the offending field, e.g. `phases[1].waypoints[0].hold_s`.
    pub field: Option<String>,
    /// What is wrong, in words.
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

impl MissionError {
    /// An error about the file as a whole (e.g. it cannot be read).
    pub fn in_file(file: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.into(),
            line: None,
            col: None,
            field: None,
            message: message.into(),
        }
    }

    /// An error at byte `offset` of the text `src`, when the parser knows it.
    pub fn at_offset(
        file: &str,
        src: &str,
        offset: Option<usize>,
        message: impl Into<String>,
    ) -> Self {
        let (line, col) = offset.map(|o| line_col(src, o)).unzip();
        Self {
            line,
            col,
            ..Self::in_file(file, message)
        }
    }
}
