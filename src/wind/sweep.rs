//! Sweeps: every sample gets its own turbulence realisation, drawn from the sample's seed
//! (so threads, shards and resume see the same), unless the sweep sets the seed's path.

/// The dotted path of the turbulence seed.
pub const TURBULENCE_SEED_PATH: &str = "environment.wind.turbulence.seed";

/// The turbulence seed of a sample: a mix of the sample's seed (splitmix64 finaliser, with a
/// constant so it differs from the sample's own stream), kept to 63 bits (a TOML integer).
pub fn turbulence_seed(sample_seed: u64) -> u64 {
    let mut z = sample_seed ^ 0x7475_7262_756c_656e; // "turbulen"
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) >> 1
}

/// Sets `environment.wind.turbulence.seed` of a scenario tree that has turbulence to the
/// sample's turbulence seed (a tree without turbulence is left alone).
pub fn draw_turbulence_seed(tree: &mut toml::Value, sample_seed: u64) {
    let turbulence = tree
        .get_mut("environment")
        .and_then(|e| e.get_mut("wind"))
        .and_then(|w| w.get_mut("turbulence"))
        .and_then(|t| t.as_table_mut());
    if let Some(t) = turbulence {
        t.insert(
            "seed".into(),
            toml::Value::Integer(turbulence_seed(sample_seed) as i64),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_differ_per_sample_and_fit_toml() {
        let seeds: std::collections::HashSet<u64> = (0..1000).map(turbulence_seed).collect();
        assert_eq!(seeds.len(), 1000);
        assert!(seeds.iter().all(|&s| s <= i64::MAX as u64));
        let mut tree: toml::Value =
            toml::from_str("[environment.wind]\nturbulence = { seed = 1 }\n").unwrap();
        draw_turbulence_seed(&mut tree, 5);
        let got = tree["environment"]["wind"]["turbulence"]["seed"].as_integer();
        assert_eq!(got, Some(turbulence_seed(5) as i64));
        let mut plain: toml::Value =
            toml::from_str("[environment.wind]\nspeed_mps = 1.0\n").unwrap();
        draw_turbulence_seed(&mut plain, 5);
        assert!(plain["environment"]["wind"].get("turbulence").is_none());
    }
}
