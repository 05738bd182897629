//! Why a file could not be loaded.
//!
//! Every message names the file, the key path inside it (`task.start.q`,
//! `link[1].ellipse.a`, `obstacle[0].path[2]`; array indices count from 0, as
//! in the TOML array they index) and what was expected there:
//!
//! ```text
//! data/scenarios/s1.toml: task.start.q: expected 2 numbers (one per link), got 3
//! ```

use std::fmt;
use std::path::{Path, PathBuf};

/// A file (scenario, experiment or arm) that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read at all.
    #[error("{}: cannot read the file: {source}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// Why it could not be read.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("{}:{line}:{column}: malformed TOML: {message}", file.display())]
    Syntax {
        /// The file.
        file: PathBuf,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// The TOML parser's message.
        message: String,
    },
    /// A key is missing, unknown, of the wrong type or has an invalid value.
    #[error("{}: {key}: {message}{}", file.display(), Line(*line))]
    Invalid {
        /// The file.
        file: PathBuf,
        /// Dotted key path, e.g. `task.start.q` or `link[1].mass`.
        key: String,
        /// What was expected and what was found, e.g. "expected 2 numbers (one per link), got 3".
        message: String,
        /// 1-based line of the offending value, when known.
        line: Option<usize>,
    },
    /// The scenario's `arm` file could not be loaded (the inner error names the arm file).
    #[error("{}: arm: {error}", file.display())]
    Arm {
        /// The scenario file that names the arm file.
        file: PathBuf,
        /// Why the arm file could not be loaded.
        error: Box<LoadError>,
    },
}

struct Line(Option<usize>);
impl fmt::Display for Line {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(l) => write!(f, " (line {l})"),
            None => Ok(()),
        }
    }
}

impl LoadError {
    pub(crate) fn invalid(file: &Path, key: impl Into<String>, message: impl Into<String>) -> Self {
        LoadError::Invalid { file: file.to_path_buf(), key: key.into(), message: message.into(), line: None }
    }

    /// The file at fault (for an arm file referenced by a scenario: the arm file).
    pub fn file(&self) -> &Path {
        match self {
            LoadError::Read { file, .. } | LoadError::Syntax { file, .. } | LoadError::Invalid { file, .. } => file,
            LoadError::Arm { error, .. } => error.file(),
        }
    }

    /// The key path at fault, if the error is about one key (`arm` for an
    /// arm file that cannot be read).
    pub fn key(&self) -> Option<&str> {
        match self {
            LoadError::Invalid { key, .. } => Some(key),
            LoadError::Arm { error, .. } => error.key().or(Some("arm")),
            _ => None,
        }
    }
}

/// Converts a serde message into "expected …, got …" where it has that shape.
pub(crate) fn reword_serde_message(msg: &str) -> String {
    // serde: "invalid type: string \"x\", expected f64"
    //        "invalid value: integer `-1`, expected usize"
    //        "invalid length 3, expected …"
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some(rest) = msg.strip_prefix(prefix) {
            if let Some((got, expected)) = rest.rsplit_once(", expected ") {
                return format!("expected {}, got {}", friendly_type(expected), short_number(got));
            }
        }
    }
    if let Some(rest) = msg.strip_prefix("invalid length ") {
        if let Some((got, expected)) = rest.split_once(", expected ") {
            return format!("expected {expected}, got {} entries", clip(got, 40));
        }
    }
    clip(msg, 300).into_owned()
}

/// `s` cut to at most `max` characters (with "…"), for echoing input in a
/// message: a 10 MB string or CSV cell must not become a 10 MB message.
pub fn clip(s: &str, max: usize) -> std::borrow::Cow<'_, str> {
    match s.char_indices().nth(max) {
        None => s.into(),
        Some((end, _)) => format!("{}…", &s[..end]).into(),
    }
}

/// serde's "floating point `1000…0.0`" (a 1e300 written out) → "floating point `1e300`".
fn short_number(got: &str) -> String {
    if let Some(inner) = got.strip_prefix("floating point `").and_then(|r| r.strip_suffix('`')) {
        if let Ok(x) = inner.parse::<f64>() {
            return format!("floating point `{}`", crate::limits::num(x));
        }
    }
    clip(got, 80).into_owned()
}

fn friendly_type(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".into(),
        "usize" | "u64" | "u32" => "a whole number >= 0".into(),
        "a boolean" | "bool" => "true or false".into(),
        "a string" => "a string".into(),
        "a sequence" => "an array".into(),
        other => other.into(),
    }
}

/// 1-based (line, column) of a byte offset.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map(|s| s.chars().count()).unwrap_or(0) + 1;
    (line, column)
}
