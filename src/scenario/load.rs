//! The one scenario loader: TOML text → tree → the wind in the form the overrides address →
//! `--set` overrides → deserialised from the canonical text (so an error's span maps back to
//! its dotted field path) → validated, once.

use super::overrides::apply_override;
use super::{Scenario, ScenarioError, ValidScenario};

/// 1-based (line, column) of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..text.floor_char_boundary_compat(offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

trait FloorBoundary {
    fn floor_char_boundary_compat(&self, i: usize) -> usize;
}

impl FloorBoundary for str {
    fn floor_char_boundary_compat(&self, mut i: usize) -> usize {
        while i > 0 && !self.is_char_boundary(i) {
            i -= 1;
        }
        i
    }
}

/// The dotted path of the key on whose line byte `offset` of `text` lies, for text written by
/// `toml::to_string` (one `key = value` per line under `[table]` / `[[array]]` headers).
fn dotted_path_at(text: &str, offset: usize) -> Option<String> {
    let offset = text.floor_char_boundary_compat(offset.min(text.len()));
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = text[line_start..line_end].trim();
    let unquote = |k: &str| k.trim().trim_matches('"').to_string();
    // The enclosing header, and for [[x]] the index of this element.
    let mut header: Option<String> = None;
    let mut header_line = "";
    for l in text[..line_start].lines().rev() {
        let l = l.trim();
        if l.starts_with('[') {
            header_line = l;
            break;
        }
    }
    if !header_line.is_empty() {
        let array = header_line.starts_with("[[");
        let name = header_line.trim_matches(|c| c == '[' || c == ']').trim();
        let name: String = name.split('.').map(unquote).collect::<Vec<_>>().join(".");
        if array {
            let tag = header_line.to_string();
            let idx = text[..line_start]
                .lines()
                .filter(|l| l.trim() == tag)
                .count()
                .saturating_sub(1);
            header = Some(format!("{name}.{idx}"));
        } else {
            header = Some(name);
        }
    }
    if line.starts_with('[') {
        let name = line.trim_matches(|c| c == '[' || c == ']');
        return Some(name.split('.').map(unquote).collect::<Vec<_>>().join("."));
    }
    let key = line.split_once('=').map(|(k, _)| unquote(k));
    match (header, key) {
        (Some(h), Some(k)) => Some(format!("{h}.{k}")),
        (None, k) => k,
        (h, None) => h,
    }
}

/// Whether `path` is dotted bare TOML keys (`cable.diameter_m`, `platform_p.link_schedule.1`).
fn is_bare_dotted_key(path: &str) -> bool {
    !path.is_empty()
        && path.split('.').all(|seg| {
            !seg.is_empty()
                && seg
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        })
}

/// Parses, overrides, deserialises and validates a scenario, every error naming the full
/// dotted field path where it can be found. `source` names the text in syntax errors.
/// The one loader: `run`, `Scenario::from_toml_str` and sweeps' base scenarios all come here.
pub fn load_scenario(
    text: &str,
    source: &str,
    overrides: &[(String, toml::Value)],
) -> Result<ValidScenario, ScenarioError> {
    let mut tree: toml::Value = toml::from_str(text).map_err(|e| {
        let at = e
            .span()
            .map(|s| {
                let (l, c) = line_col(text, s.start);
                format!(" ({source}, line {l}, column {c})")
            })
            .unwrap_or_default();
        // Only a key TOML could hold names a field: in text that is no TOML (a README), the
        // words before an `=` are not one.
        let field = e
            .span()
            .and_then(|s| dotted_path_at(text, s.start))
            .filter(|f| is_bare_dotted_key(f));
        let reason = match &field {
            Some(_) => format!("{}{at}", e.message().trim()),
            None => format!("not valid TOML: {}{at}", e.message().trim()),
        };
        ScenarioError::new(field.unwrap_or_default(), reason)
    })?;
    // The wind takes the form the paths address, as in a sweep (the same code).
    let paths: Vec<&str> = overrides.iter().map(|(p, _)| p.as_str()).collect();
    crate::scenario::overrides::adapt_wind(&mut tree, &paths);
    for (path, value) in overrides {
        apply_override(&mut tree, path, value.clone())
            .map_err(|e| ScenarioError::new(e.field, format!("{} (in --set {path})", e.reason)))?;
    }
    from_tree(&tree)
}

/// Deserialises and validates a TOML tree (overrides applied): the loader's last steps.
pub fn from_tree(tree: &toml::Value) -> Result<ValidScenario, ScenarioError> {
    // Deserialise from the canonical text so that a span maps back to a dotted path.
    let canonical = toml::to_string(tree).map_err(|e| ScenarioError::new("", e.to_string()))?;
    let scenario: Scenario = toml::from_str(&canonical).map_err(|e| {
        let msg = e.message().trim().to_string();
        let named = msg
            .split('`')
            .nth(1)
            .filter(|_| msg.contains("field"))
            .map(str::to_string);
        let path = e.span().and_then(|s| dotted_path_at(&canonical, s.start));
        // An unknown or missing key: its table's path plus the key.
        let field = match (path, named) {
            (Some(p), Some(k)) if p.ends_with(&k) || p.ends_with(&format!(".{k}")) => p,
            (Some(p), Some(k)) if msg.starts_with("missing field") => format!("{p}.{k}"),
            (Some(p), Some(k)) if msg.starts_with("unknown field") => {
                let table = p.rsplit_once('.').map(|(t, _)| t.to_string());
                table.map_or(k.clone(), |t| format!("{t}.{k}"))
            }
            (Some(p), _) => p,
            (None, Some(k)) => k,
            (None, None) => String::new(),
        };
        ScenarioError::new(field, msg)
    })?;
    scenario.validated()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dotted_paths_from_canonical_text() {
        let text = "name = \"x\"\n[cable]\ndiameter_m = 1.0\n[[p.link_schedule]]\nlength_m = 1\n[[p.link_schedule]]\nlength_m = -4\n";
        let at = |s: &str| dotted_path_at(text, text.find(s).unwrap());
        assert_eq!(at("\"x\"").as_deref(), Some("name"));
        assert_eq!(at("1.0").as_deref(), Some("cable.diameter_m"));
        assert_eq!(at("-4").as_deref(), Some("p.link_schedule.1.length_m"));
    }
}
