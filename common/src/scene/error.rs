//! Scene errors that name the file, line, key, value and what is allowed.

use std::fmt;
use std::path::PathBuf;

/// What went wrong, by class (tests match on this; users read the message).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneErrorKind {
    /// The file could not be read.
    Io,
    /// Not valid TOML.
    Syntax,
    /// A key the format does not have.
    UnknownKey,
    /// A required key is absent.
    MissingKey,
    /// A value of the wrong type or an unknown variant.
    InvalidType,
    /// A value of the right type that is not allowed (a spacing of 0, a block outside the domain...).
    InvalidValue,
    /// A `--set key=value` override that cannot be applied.
    BadOverride,
}

/// One scene error, with where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    pub kind: SceneErrorKind,
    /// The scene file.
    pub file: PathBuf,
    /// 1-based line and column in the file, when the error is located in it.
    pub line: Option<(usize, usize)>,
    /// Dotted key path, e.g. `fluid[0].max` (empty when not about one key).
    pub key: String,
    /// The offending value as written, if any.
    pub value: Option<String>,
    /// The `--set` override the value came from, if it did.
    pub from_override: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, col)) = self.line {
            write!(f, ":{line}:{col}")?;
        }
        write!(f, ": ")?;
        if let Some(o) = &self.from_override {
            write!(f, "(from --set {o}) ")?;
        }
        if !self.key.is_empty() {
            write!(f, "`{}`", self.key)?;
            if let Some(v) = &self.value {
                write!(f, " = {v}")?;
            }
            write!(f, ": ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for SceneError {}

/// The closest of `candidates` to `word`, if it is close enough to be a likely typo.
pub(crate) fn closest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    candidates
        .iter()
        .map(|c| (strsim::damerau_levenshtein(word, c), *c))
        .filter(|(d, c)| *d <= 2.max(c.len() / 3))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}
