//! Reading a scene: TOML text -> overrides -> typed [`Scene`] -> validation.
//! Every failure becomes a [`SceneError`] located in the file.

use std::path::Path;

use toml::de::{DeTable, DeValue};

use super::error::closest;
use super::validate::validate;
use super::{Scene, SceneError, SceneErrorKind};

/// A `--set key=value` override, e.g. `physics.c0_factor=20` or `fluid.0.max=[1,2,0.5]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Key path, split on dots.
    pub path: Vec<String>,
    /// The value as TOML.
    pub value: toml::Value,
    /// The text as given.
    pub raw: String,
}

impl Override {
    /// Parses `key=value`; the value is read as TOML, or as a string if it is not TOML.
    pub fn parse(raw: &str) -> Result<Self, String> {
        let (key, value) = raw.split_once('=').ok_or_else(|| {
            format!("`--set {raw}`: expected key=value, e.g. physics.c0_factor=20")
        })?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(format!(
                "`--set {raw}`: the key must be a dotted path such as output.duration or fluid.0.max"
            ));
        }
        let value = value.trim();
        let value = match format!("v = {value}").parse::<toml::Table>() {
            Ok(mut t) => t.remove("v").expect("parsed key"),
            Err(_) => toml::Value::String(value.to_string()),
        };
        Ok(Self {
            path: key.split('.').map(str::to_string).collect(),
            value,
            raw: raw.to_string(),
        })
    }
}

/// Reads, overrides, parses and validates the scene at `path`.
pub fn load_scene(path: &Path, overrides: &[Override]) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        kind: SceneErrorKind::Io,
        file: path.to_path_buf(),
        line: None,
        key: String::new(),
        value: None,
        from_override: None,
        message: format!("cannot read the scene file: {e} (check the path; scenes/ has examples)"),
    })?;
    let mut scene = parse_scene(&text, path, overrides)?;
    scene.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok(scene)
}

/// Parses and validates scene `text`; `file` is only used in messages and to resolve
/// relative paths.
pub fn parse_scene(text: &str, file: &Path, overrides: &[Override]) -> Result<Scene, SceneError> {
    let ctx = Context { text, file };
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let line = e.span().map(|s| ctx.line_col(s.start));
        ctx.error(
            SceneErrorKind::Syntax,
            line,
            String::new(),
            None,
            None,
            e.message().to_string() + " (the file is not valid TOML)",
        )
    })?;
    for o in overrides {
        apply_override(&mut table, o).map_err(|message| {
            ctx.error(
                SceneErrorKind::BadOverride,
                None,
                o.path.join("."),
                None,
                Some(o.raw.clone()),
                message,
            )
        })?;
    }
    super::quality::apply(&mut table);
    let mut scene: Scene = serde_path_to_error::deserialize(toml::Value::Table(table))
        .map_err(|e| ctx.deserialize_error(&e, overrides))?;
    scene.base_dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
    if let Some(issue) = validate(&scene).into_iter().next() {
        return Err(ctx.located(issue.kind, &issue.path, issue.message, overrides));
    }
    Ok(scene)
}

fn apply_override(table: &mut toml::Table, o: &Override) -> Result<(), String> {
    let mut value: &mut toml::Value = table
        .entry(o.path[0].clone())
        .or_insert_with(|| toml::Value::Table(Default::default()));
    for segment in &o.path[1..] {
        value = match value {
            toml::Value::Table(t) => t
                .entry(segment.clone())
                .or_insert_with(|| toml::Value::Table(Default::default())),
            toml::Value::Array(a) => {
                let len = a.len();
                let index: usize = segment.parse().map_err(|_| {
                    format!("`{segment}` is not an index: this key holds an array of {len}")
                })?;
                a.get_mut(index)
                    .ok_or_else(|| format!("index {index} is out of range: the array has {len}"))?
            }
            _ => {
                return Err(format!(
                    "cannot descend into `{segment}`: the key above holds a value, not a table"
                ));
            }
        };
    }
    *value = o.value.clone();
    Ok(())
}

/// One path segment of a key.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Seg {
    Key(String),
    Index(usize),
}

pub(crate) fn path_string(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

struct Context<'a> {
    text: &'a str,
    file: &'a Path,
}

impl Context<'_> {
    fn line_col(&self, offset: usize) -> (usize, usize) {
        let before = &self.text[..offset.min(self.text.len())];
        let line = before.matches('\n').count() + 1;
        let col = before.len() - before.rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
        (line, col)
    }

    fn error(
        &self,
        kind: SceneErrorKind,
        line: Option<(usize, usize)>,
        key: String,
        value: Option<String>,
        from_override: Option<String>,
        message: String,
    ) -> SceneError {
        SceneError {
            kind,
            file: self.file.to_path_buf(),
            line,
            key,
            value,
            from_override,
            message,
        }
    }

    /// An error about the key at `path`: located in the file (line and the value as
    /// written), or attributed to the override that set it.
    fn located(
        &self,
        kind: SceneErrorKind,
        path: &[Seg],
        message: String,
        overrides: &[Override],
    ) -> SceneError {
        let key = path_string(path);
        if let Some(o) = overrides.iter().find(|o| override_covers(o, path)) {
            return self.error(
                kind,
                None,
                key,
                Some(o.value.to_string()),
                Some(o.raw.clone()),
                message,
            );
        }
        let (span, exact, table) = self.span_of(path);
        let value = if exact && !table {
            span.clone().map(|s| self.text[s].trim().to_string())
        } else {
            None
        };
        let line = span.map(|s| self.line_col(s.start));
        self.error(kind, line, key, value, None, message)
    }

    /// Span of the value at `path` (or of the deepest key that exists), whether it
    /// is exact, and whether the value is a table.
    fn span_of(&self, path: &[Seg]) -> (Option<std::ops::Range<usize>>, bool, bool) {
        let Ok(doc) = DeTable::parse(self.text) else {
            return (None, false, false);
        };
        let mut span = None;
        let mut current: &DeValue = &DeValue::Table(doc.get_ref().clone());
        for (depth, seg) in path.iter().enumerate() {
            let next = match (seg, current) {
                (Seg::Key(k), DeValue::Table(t)) => t
                    .iter()
                    .find(|(key, _)| key.get_ref().as_ref() == k.as_str())
                    .map(|(_, v)| v),
                (Seg::Index(i), DeValue::Array(a)) => a.get(*i),
                _ => None,
            };
            match next {
                Some(v) => {
                    span = Some(v.span());
                    current = v.get_ref();
                }
                None => return (span, depth == path.len(), false),
            }
        }
        (span, true, matches!(current, DeValue::Table(_)))
    }

    fn deserialize_error(
        &self,
        e: &serde_path_to_error::Error<toml::de::Error>,
        overrides: &[Override],
    ) -> SceneError {
        let mut path: Vec<Seg> = e
            .path()
            .iter()
            .filter_map(|s| match s {
                serde_path_to_error::Segment::Map { key } => Some(Seg::Key(key.clone())),
                serde_path_to_error::Segment::Seq { index } => Some(Seg::Index(*index)),
                serde_path_to_error::Segment::Enum { .. }
                | serde_path_to_error::Segment::Unknown => None,
            })
            .collect();
        let raw = e.inner().message().to_string();
        let (kind, message) = if let Some(rest) = raw.strip_prefix("unknown field ") {
            let (word, allowed) = backticked(rest);
            // The path ends at the unknown key already for maps; make sure it names it.
            if path.last() != Some(&Seg::Key(word.clone())) {
                path.push(Seg::Key(word.clone()));
            }
            let hint = closest(
                &word,
                &allowed.iter().map(String::as_str).collect::<Vec<_>>(),
            )
            .map(|c| format!("did you mean `{c}`? "))
            .unwrap_or_default();
            (
                SceneErrorKind::UnknownKey,
                format!(
                    "unknown key `{word}`; {hint}allowed here: {}",
                    allowed.join(", ")
                ),
            )
        } else if let Some(rest) = raw.strip_prefix("unknown variant ") {
            let (word, allowed) = backticked(rest);
            let hint = closest(
                &word,
                &allowed.iter().map(String::as_str).collect::<Vec<_>>(),
            )
            .map(|c| format!("did you mean `{c}`? "))
            .unwrap_or_default();
            (
                SceneErrorKind::InvalidType,
                format!(
                    "unknown choice `{word}`; {hint}allowed: {}",
                    allowed.join(", ")
                ),
            )
        } else if let Some(rest) = raw.strip_prefix("missing field ") {
            let (word, _) = backticked(rest);
            path.push(Seg::Key(word.clone()));
            (
                SceneErrorKind::MissingKey,
                format!("the required key `{word}` is missing"),
            )
        } else {
            (
                SceneErrorKind::InvalidType,
                raw.replace("invalid type: ", "wrong type: "),
            )
        };
        let mut err = self.located(kind, &path, message, overrides);
        if kind == SceneErrorKind::MissingKey {
            err.value = None;
        }
        err
    }
}

fn override_covers(o: &Override, path: &[Seg]) -> bool {
    let as_text: Vec<String> = path
        .iter()
        .map(|s| match s {
            Seg::Key(k) => k.clone(),
            Seg::Index(i) => i.to_string(),
        })
        .collect();
    as_text.starts_with(&o.path) || o.path.starts_with(&as_text) && !as_text.is_empty()
}

/// Splits "`word`, expected one of `a`, `b`" into the first backticked word and the rest.
fn backticked(text: &str) -> (String, Vec<String>) {
    let mut words = text.split('`').skip(1).step_by(2).map(str::to_string);
    let first = words.next().unwrap_or_default();
    (first, words.collect())
}
