//! `dotted.path=value` overrides applied to the TOML tree before deserialisation, so that
//! `--set` and sweep parameters reach every field of the schema with the same names.

use super::ScenarioError;

/// Parses the right-hand side of `--set key=value`: a TOML value (`40`, `[1, 2, 3]`,
/// `"spline"`, `{ t_s = [0, 1], value = [0, 100] }`), or a bare string if that fails.
pub fn parse_override_value(text: &str) -> toml::Value {
    let wrapped = format!("v = {text}");
    match toml::from_str::<toml::Table>(&wrapped) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(text.to_string())),
        Err(_) => toml::Value::String(text.to_string()),
    }
}

/// Sets `path` (dot-separated; a numeric segment indexes an array) in `tree` to `value`,
/// creating missing tables. Unknown keys are left for the strict deserialiser to reject, so
/// the error names the field.
pub fn apply_override(
    tree: &mut toml::Value,
    path: &str,
    value: toml::Value,
) -> Result<(), ScenarioError> {
    let segments: Vec<&str> = path.split('.').collect();
    if path.is_empty() || segments.iter().any(|s| s.is_empty()) {
        return Err(ScenarioError::new(path, "empty segment in dotted path"));
    }
    let mut node = tree;
    for (i, seg) in segments.iter().enumerate() {
        let last = i + 1 == segments.len();
        let here = segments[..=i].join(".");
        node = match node {
            toml::Value::Table(t) => {
                if last {
                    t.insert(seg.to_string(), value);
                    return Ok(());
                }
                t.entry(seg.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let idx: usize = seg.parse().map_err(|_| {
                    ScenarioError::new(&here, "this is an array: index it with a number")
                })?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| {
                    ScenarioError::new(&here, format!("index {idx} out of range (length {len})"))
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(ScenarioError::new(
                    &here,
                    "cannot descend into a value that is not a table or array",
                ))
            }
        };
    }
    Ok(())
}
