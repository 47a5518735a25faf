//! `dotted.path=value` overrides applied to the TOML tree before deserialisation, so that
//! `--set` and sweep parameters reach every field of the schema with the same names.

use super::ScenarioError;

/// Parses the right-hand side of `--set key=value`: a TOML value (`40`, `[1, 2, 3]`,
/// `"spline"`, `{ t_s = [0, 1], value = [0, 100] }`), or a bare string if that fails.
pub fn parse_override_value(text: &str) -> toml::Value {
    try_parse_override_value(text).unwrap_or_else(|_| toml::Value::String(text.to_string()))
}

/// As [`parse_override_value`], but text that reads as a number and is no TOML value (an
/// integer beyond 64 bits, `1.2.3`) is an error, the reason: taken as a string it would be
/// reported as a type mismatch far from its cause.
pub fn try_parse_override_value(text: &str) -> Result<toml::Value, String> {
    let wrapped = format!("v = {text}");
    match toml::from_str::<toml::Table>(&wrapped) {
        Ok(mut t) => Ok(t
            .remove("v")
            .unwrap_or(toml::Value::String(text.to_string()))),
        Err(_) if looks_numeric(text) => Err(format!(
            "`{text}` is not a number TOML can hold (integers are 64-bit, at most {}; a float needs digits on both sides of the point); to pass it as text, quote it",
            i64::MAX
        )),
        Err(_) => Ok(toml::Value::String(text.to_string())),
    }
}

/// Whether `text` starts like a number: an optional sign, then a digit (or `.` and a digit).
fn looks_numeric(text: &str) -> bool {
    let t = text.trim();
    let t = t.strip_prefix(['+', '-']).unwrap_or(t);
    let t = t.strip_prefix('.').unwrap_or(t);
    t.starts_with(|c: char| c.is_ascii_digit())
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

/// Applies `--set` overrides the way a sweep applies its parameters: the base wind first takes
/// the form (polar or vector) the paths address, so `environment.wind.speed_mps=2` works on a
/// scenario whose wind is given as `vector_mps`.
pub fn apply_overrides(
    tree: &mut toml::Value,
    overrides: &[(String, toml::Value)],
) -> Result<(), ScenarioError> {
    let paths: Vec<&str> = overrides.iter().map(|(p, _)| p.as_str()).collect();
    adapt_wind(tree, &paths);
    for (path, value) in overrides {
        apply_override(tree, path, value.clone())?;
    }
    Ok(())
}

/// Converts the base wind between its two forms when parameters address the other form, so
/// `environment.wind.speed_mps` and `.azimuth_deg` can be swept on a base with `vector_mps`.
pub fn adapt_wind(tree: &mut toml::Value, paths: &[&str]) {
    let polar = paths.iter().any(|p| {
        matches!(
            *p,
            "environment.wind.speed_mps"
                | "environment.wind.azimuth_deg"
                | "environment.wind.elevation_deg"
        )
    });
    let vector = paths
        .iter()
        .any(|p| p.starts_with("environment.wind.vector_mps"));
    let Some(wind) = tree
        .get_mut("environment")
        .and_then(|e| e.get_mut("wind"))
        .and_then(|w| w.as_table_mut())
    else {
        return;
    };
    if polar {
        if let Some(toml::Value::Array(v)) = wind.remove("vector_mps") {
            let c: Vec<f64> = v
                .iter()
                .map(|x| {
                    x.as_float()
                        .or(x.as_integer().map(|i| i as f64))
                        .unwrap_or(0.0)
                })
                .collect();
            if c.len() == 3 {
                let speed = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
                let az = c[2].atan2(c[0]).to_degrees();
                let el = if speed > 0.0 {
                    (c[1] / speed).asin().to_degrees()
                } else {
                    0.0
                };
                wind.insert("speed_mps".into(), toml::Value::Float(speed));
                wind.insert("azimuth_deg".into(), toml::Value::Float(az));
                wind.insert("elevation_deg".into(), toml::Value::Float(el));
            }
        }
    } else if vector && !wind.contains_key("vector_mps") {
        let speed = wind
            .get("speed_mps")
            .and_then(|x| x.as_float())
            .unwrap_or(0.0);
        let az = wind
            .get("azimuth_deg")
            .and_then(|x| x.as_float())
            .unwrap_or(0.0)
            .to_radians();
        let el = wind
            .get("elevation_deg")
            .and_then(|x| x.as_float())
            .unwrap_or(0.0)
            .to_radians();
        wind.remove("speed_mps");
        wind.remove("azimuth_deg");
        wind.remove("elevation_deg");
        let v = [
            speed * el.cos() * az.cos(),
            speed * el.sin(),
            speed * el.cos() * az.sin(),
        ];
        wind.insert(
            "vector_mps".into(),
            toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect()),
        );
    }
}
