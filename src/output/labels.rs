//! Plain labels with units for the names a figure shows: the scenario's dotted paths (sweep
//! parameters, grid axes) and the results' metric names. One table, used by every plot, so a
//! person reads "wind speed (m/s)", not `environment.wind.speed_mps`. (The plot font draws
//! T̄'s combining macron beside the T, so T̄ is named in words.)

/// (name, plain label), the name a dotted path or a results column.
const LABELS: &[(&str, &str)] = &[
    ("platform_c.tension_limit_n", "tension limit T̄ (N)"),
    ("platform_c.container_m", "container (m)"),
    ("platform_c.split_length_m", "split length (m)"),
    ("environment.wind.vector_mps", "wind [n1, n2, n3] (m/s)"),
    ("environment.wind.vector_mps.0", "back wind along n1 (m/s)"),
    (
        "environment.wind.vector_mps.1",
        "vertical wind along n2 (m/s)",
    ),
    ("environment.wind.vector_mps.2", "side wind along n3 (m/s)"),
    ("environment.wind.speed_mps", "wind speed (m/s)"),
    ("environment.wind.azimuth_deg", "wind azimuth (°)"),
    ("environment.wind.elevation_deg", "wind elevation (°)"),
    ("environment.air_density_kg_m3", "air density (kg/m³)"),
    ("environment.gravity_mps2", "gravity (m/s²)"),
    ("cable.diameter_m", "cable diameter (m)"),
    ("cable.linear_density_kg_m", "cable mass per length (kg/m)"),
    ("cable.drag_normal", "normal drag coefficient"),
    ("cable.drag_tangential", "tangential drag coefficient"),
    ("cable.axial_stiffness_n", "axial stiffness EA (N)"),
    (
        "platform_p.track.y_terms.0.amplitude_m",
        "TP's sideways amplitude (m)",
    ),
    (
        "platform_p.track.z_terms.0.amplitude_m",
        "TP's n3 amplitude (m)",
    ),
    ("max_tension_c_n", "peak tension at Ĉ (N)"),
    ("max_tension_n", "peak tension, any link (N)"),
    (
        "max_tension_before_empty_n",
        "peak tension before the container empties (N)",
    ),
    (
        "max_tension_after_empty_n",
        "peak tension from the emptying on (N)",
    ),
    ("payout_c_m", "cable paid out from C (m)"),
    ("payout_p_m", "cable released at P (m)"),
    ("container_empty_s", "time the container empties (s)"),
    ("payout_start_s", "time the payout starts (s)"),
    ("container_emptied", "container emptied (0/1)"),
    ("links_c", "links released from C"),
    ("links_p", "links released from P"),
    ("n_links_end", "links at the end"),
    ("min_clearance_c_m", "least clearance to Ĉ (m)"),
    ("min_clearance_p_m", "least clearance to P̄ (m)"),
    ("arrest_impulse_n_s", "arrest impulse (N·s)"),
    ("weibull_risk", "Weibull risk (−ln survival)"),
    ("min_container_m", "smallest container (m)"),
];

/// The SI suffixes of names (`_m`, `_n`, `_s`, …) and their units, longest first.
const UNITS: &[(&str, &str)] = &[
    ("_n_m2_s", "N·m²·s"),
    ("_kg_m3", "kg/m³"),
    ("_rad_s", "rad/s"),
    ("_mps2", "m/s²"),
    ("_n_m2", "N·m²"),
    ("_kg_m", "kg/m"),
    ("_mps", "m/s"),
    ("_n_s", "N·s"),
    ("_rad", "rad"),
    ("_deg", "°"),
    ("_m", "m"),
    ("_n", "N"),
    ("_s", "s"),
    ("_j", "J"),
];

/// (suffix, unit) of a name's SI suffix, for names the table lacks.
fn unit_of(name: &str) -> Option<(&'static str, &'static str)> {
    UNITS
        .iter()
        .copied()
        .find(|(suffix, _)| name.ends_with(suffix))
}

/// The plain label of a dotted path or metric name: the table's, else the last segment in
/// words with the unit of its suffix (`platform_p.link_schedule.1.length_m` → "length (m)").
pub fn plain_label(name: &str) -> String {
    if let Some((_, l)) = LABELS.iter().find(|(n, _)| *n == name) {
        return (*l).to_string();
    }
    // an element of an array (`platform_p.release_rate_mps.value.1`): the array's name,
    // the index in brackets
    let segments: Vec<&str> = name.split('.').collect();
    let named = segments
        .iter()
        .rposition(|s| !s.chars().all(|c| c.is_ascii_digit()) && *s != "value")
        .unwrap_or(segments.len() - 1);
    let index: Vec<&str> = segments[named + 1..]
        .iter()
        .copied()
        .filter(|s| s.chars().all(|c| c.is_ascii_digit()))
        .collect();
    if !index.is_empty() {
        let base = plain_label(&segments[..=named].join("."));
        let tag = format!(" [{}]", index.join(", "));
        return match base.rsplit_once(" (") {
            Some((words, unit)) => format!("{words}{tag} ({unit}"),
            None => base + &tag,
        };
    }
    let last = name.rsplit('.').next().unwrap_or(name);
    match unit_of(last) {
        Some((suffix, unit)) => format!(
            "{} ({unit})",
            last[..last.len() - suffix.len()].replace('_', " ")
        ),
        None => last.replace('_', " "),
    }
}

/// The plain label split into its words and its unit: ("peak tension at Ĉ", Some("N")), for a
/// sentence that puts the unit after a number ("P(peak tension at Ĉ > 40 N)").
pub fn plain_name_and_unit(name: &str) -> (String, Option<String>) {
    let label = plain_label(name);
    match label.rsplit_once(" (") {
        Some((words, unit)) if unit.ends_with(')') => {
            (words.to_string(), Some(unit[..unit.len() - 1].to_string()))
        }
        _ => (label, None),
    }
}

/// "P(words > threshold unit)": the probability that the metric `name` exceeds `threshold`.
pub fn exceedance_phrase(name: &str, threshold: f64) -> String {
    match plain_name_and_unit(name) {
        (words, Some(unit)) if unit.chars().next().is_some_and(|c| !c.is_ascii_digit()) => {
            format!("P({words} > {threshold} {unit})")
        }
        (words, _) => format!("P({words} > {threshold})"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_and_the_suffix_rule() {
        assert_eq!(
            plain_label("environment.wind.speed_mps"),
            "wind speed (m/s)"
        );
        assert_eq!(plain_label("max_tension_c_n"), "peak tension at Ĉ (N)");
        assert_eq!(
            plain_label("platform_p.link_schedule.1.length_m"),
            "length (m)"
        );
        assert_eq!(
            plain_label("cable.bending_stiffness_n_m2"),
            "bending stiffness (N·m²)"
        );
        assert_eq!(plain_label("simulation.max_links"), "max links");
        assert_eq!(
            plain_label("platform_p.release_rate_mps.value.1"),
            "release rate [1] (m/s)"
        );
        assert_eq!(
            exceedance_phrase("max_tension_c_n", 40.0),
            "P(peak tension at Ĉ > 40 N)"
        );
        assert_eq!(
            exceedance_phrase("container_emptied", 0.5),
            "P(container emptied > 0.5)"
        );
        // every table entry's unit agrees with its name's suffix
        for (name, label) in LABELS {
            if let Some((_, u)) = unit_of(name.rsplit('.').next().unwrap()) {
                assert!(label.contains(&format!("({u})")), "{name}: {label}");
            }
        }
    }
}
