//! `quality = "preview" | "production" | "validation"`: presets chosen from the
//! accuracy study (docs/accuracy.md, "Presets", where each one's measured error
//! and cost are). A preset scales the scene's spacing and gives the settings it
//! lists to every key the scene (with its `--set` overrides) leaves unset; a key
//! the scene sets always wins.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quality {
    /// Twice the spacing (an eighth of the particles), a longer time step: to look
    /// at a scene's motion quickly.
    Preview,
    /// The scene as written, with the defaults.
    Production,
    /// Half the spacing (eight times the particles): to check a result against a
    /// reference. (A stiffer fluid, `physics.c0_factor = 20`, halves the
    /// compression for twice the time; the study's axis tables show what it buys.)
    Validation,
}

impl Quality {
    pub const ALL: [Quality; 3] = [Quality::Preview, Quality::Production, Quality::Validation];

    pub fn name(self) -> &'static str {
        match self {
            Quality::Preview => "preview",
            Quality::Production => "production",
            Quality::Validation => "validation",
        }
    }

    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|q| q.name() == name)
    }

    /// The scene's `spacing` is multiplied by this.
    pub fn spacing_factor(self) -> f64 {
        match self {
            Quality::Preview => 2.0,
            Quality::Production => 1.0,
            Quality::Validation => 0.5,
        }
    }

    /// The settings the preset gives where the scene sets none: dotted key, TOML value.
    pub fn settings(self) -> &'static [(&'static str, &'static str)] {
        match self {
            Quality::Preview => &[("physics.c0_factor", "5.0")],
            Quality::Production => &[],
            Quality::Validation => &[],
        }
    }
}

/// Applies the table's `quality` preset, if it names one (an unknown name is
/// left for deserialization to report with the allowed ones).
pub(crate) fn apply(table: &mut toml::Table) {
    let Some(quality) = table
        .get("quality")
        .and_then(|v| v.as_str())
        .and_then(Quality::from_name)
    else {
        return;
    };
    let factor = quality.spacing_factor();
    match table.get_mut("spacing") {
        Some(toml::Value::Float(s)) => *s *= factor,
        Some(v @ toml::Value::Integer(_)) => {
            *v = toml::Value::Float(v.as_integer().unwrap_or(0) as f64 * factor)
        }
        _ => {} // missing or not a number: deserialization says so
    }
    for (key, value) in quality.settings() {
        let value: toml::Value = format!("v = {value}")
            .parse::<toml::Table>()
            .ok()
            .and_then(|mut t| t.remove("v"))
            .expect("presets hold valid TOML");
        let mut path = key.split('.').peekable();
        let mut at = &mut *table;
        while let Some(segment) = path.next() {
            if path.peek().is_none() {
                at.entry(segment).or_insert(value);
                break;
            }
            let next = at
                .entry(segment)
                .or_insert_with(|| toml::Value::Table(Default::default()));
            match next {
                toml::Value::Table(t) => at = t,
                _ => break, // not a table: deserialization reports it
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn applied(text: &str) -> toml::Table {
        let mut t: toml::Table = text.parse().unwrap();
        apply(&mut t);
        t
    }

    #[test]
    fn a_preset_scales_the_spacing_and_fills_only_what_the_scene_leaves_unset() {
        let t = applied("quality = \"preview\"\nspacing = 0.01\n");
        assert_eq!(t["spacing"].as_float(), Some(0.02));
        assert_eq!(t["physics"]["c0_factor"].as_float(), Some(5.0));
        let t = applied("quality = \"preview\"\nspacing = 1\n[physics]\nc0_factor = 12.0\n");
        assert_eq!(t["spacing"].as_float(), Some(2.0));
        assert_eq!(
            t["physics"]["c0_factor"].as_float(),
            Some(12.0),
            "the scene's own value wins"
        );
        let t = applied("quality = \"validation\"\nspacing = 0.01\n");
        assert_eq!(t["spacing"].as_float(), Some(0.005));
        assert!(!t.contains_key("physics"));
        let t = applied("quality = \"production\"\nspacing = 0.01\n");
        assert_eq!(t["spacing"].as_float(), Some(0.01));
        assert!(!t.contains_key("physics"));
        // Unknown names and odd types are left to deserialization.
        let t = applied("quality = \"fast\"\nspacing = 0.01\n");
        assert_eq!(t["spacing"].as_float(), Some(0.01));
        let t = applied("quality = \"preview\"\nspacing = 0.01\nphysics = 3\n");
        assert_eq!(t["physics"].as_integer(), Some(3));
    }
}
