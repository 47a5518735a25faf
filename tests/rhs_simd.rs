//! The AVX2 copy of the right-hand side reproduces the portable copy bit for bit: derivatives
//! on random states at several N, and a whole run of the paper example. One test in its own
//! binary, because the path switch is process-wide.

use cablesweep::dynamics::{evaluate, Workspace};
use cablesweep::model::TipMode;
use cablesweep::scenario::{parse_override_value, SolverChoice, PAPER_EXAMPLE_TOML};
use cablesweep::simd::{avx2_available, force_path, Path};
use cablesweep::state::{CMode, State, Y_HEAD, Y_PER_LINK};
use cablesweep::trajectory::Vec3;
use cablesweep::{simulate, Model, RunOptions, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cable(n: usize, tip: &str) -> (Model, State) {
    let points: Vec<String> = (0..=n)
        .map(|k| {
            let x = k as f64;
            format!("[{x}, {}, {}]", -0.002 * x * x, 0.001 * x)
        })
        .collect();
    let toml = format!(
        "{}\n[initial_cable]\nkind = \"polyline\"\npoints_m = [{}]\n",
        PAPER_EXAMPLE_TOML.replace(
            "[initial_cable]\nkind = \"single_link\"\nlength_m = 1.0\n",
            ""
        ),
        points.join(", ")
    );
    let on_track = tip.contains("track");
    let tip = if on_track {
        "{ condition = \"free\" }"
    } else {
        tip
    };
    let ov = [
        ("simulation.max_links", "1024"),
        ("tip", tip),
        (
            "platform_c.path",
            "{ kind = \"fixed\", point_m = [0.0, 0.0, 0.0] }",
        ),
    ]
    .map(|(k, v)| (k.to_string(), parse_override_value(v)));
    let sc = Scenario::from_toml_with_overrides(&toml, &ov).expect("scenario");
    let mut model = Model::new(&sc).expect("model");
    if on_track {
        // the sag does not end on TP: the evaluation projects the tip onto TP wherever it is
        model.tip = TipMode::Track;
    }
    let state = State::initial(&model);
    (model, state)
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// Every derivative, tension and evaluation scalar on one path.
fn derivatives(path: Path, cases: &[(Model, State)]) -> Vec<Vec<u64>> {
    assert_eq!(force_path(path), path);
    let mut out = Vec::new();
    for (model, state) in cases {
        for solver in [
            SolverChoice::ThreePass,
            SolverChoice::Stable,
            SolverChoice::Auto,
        ] {
            let mut dy = vec![0.0; state.y.len()];
            let mut ws = Workspace::default();
            let e = match evaluate(model, &state.modes, 0.1, &state.y, &mut dy, &mut ws, solver) {
                Ok(e) => e,
                // (one prescribed-tip link of fixed length is indeterminate: same failure)
                Err(e) => {
                    out.push(e.text().bytes().map(u64::from).collect());
                    continue;
                }
            };
            let mut v = bits(&dy);
            v.extend(bits(&ws.sol.tension));
            v.extend(bits(&[
                e.tension_c,
                e.lddot,
                e.turning,
                e.residual,
                e.tip_force.x,
                e.tip_force.y,
                e.tip_force.z,
            ]));
            out.push(v);
        }
    }
    out
}

#[test]
fn avx2_path_reproduces_the_portable_path_bit_for_bit() {
    if !avx2_available() {
        eprintln!("SKIP: this CPU has no AVX2, there is only the portable path");
        return;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut cases = Vec::new();
    // N covering the packed loops' remainders (1–3, 5, 17) and long chains
    for &n in &[1usize, 2, 3, 5, 17, 64, 193, 512] {
        for tip in [
            "{ condition = \"track\" }",
            "{ condition = \"free\" }",
            "{ condition = \"fixed\" }",
        ] {
            let (model, mut state) = cable(n, tip);
            for k in 0..n {
                let i = Y_HEAD + Y_PER_LINK * k;
                let u = Vec3::new(
                    state.y[i] + rng.gen_range(-0.1..0.1),
                    state.y[i + 1] + rng.gen_range(-0.1..0.1),
                    state.y[i + 2] + rng.gen_range(-0.1..0.1),
                )
                .normalize();
                let w = Vec3::new(
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                );
                let w = w - u * w.dot(&u);
                state.y[i..i + 3].copy_from_slice(u.as_slice());
                state.y[i + 3..i + 6].copy_from_slice(w.as_slice());
            }
            state.y[1] = rng.gen_range(0.0..3.0);
            for mode in [CMode::Holding, CMode::Paying, CMode::Disconnected] {
                let mut s = state.clone();
                s.modes.c_mode = mode;
                cases.push((model.clone(), s));
            }
        }
    }
    let portable = derivatives(Path::Portable, &cases);
    let avx2 = derivatives(Path::Avx2, &cases);
    assert_eq!(portable.len(), avx2.len());
    for (i, (a, b)) in portable.iter().zip(&avx2).enumerate() {
        assert!(
            a == b,
            "case {i}: the AVX2 path's bits differ from the portable path's"
        );
    }

    // A whole run: the paper example's first 0.6 s (22 links released from P, ≈ 5 000
    // evaluations), every recorded number but the wall time compared bit for bit.
    let sc = Scenario::from_toml_with_overrides(
        PAPER_EXAMPLE_TOML,
        &[
            ("simulation.t_end_s", "0.6"),
            ("simulation.snapshot_times_s", "[0.5]"),
        ]
        .map(|(k, v)| (k.to_string(), parse_override_value(v))),
    )
    .expect("paper example");
    let model = Model::new(&sc).expect("model");
    let run = |path: Path| {
        assert_eq!(force_path(path), path);
        let mut run = simulate(
            &model,
            &RunOptions {
                record: true,
                ..Default::default()
            },
        );
        assert_eq!(run.summary.status, "ok", "{}", run.summary.reason);
        run.summary.wall_s = 0.0;
        (
            serde_json::to_string(&run.summary).unwrap(),
            format!("{:?}", run.timeseries),
            format!("{:?}", run.events),
            format!("{:?}", run.links),
        )
    };
    let (a, b) = (run(Path::Portable), run(Path::Avx2));
    assert!(a.0 == b.0, "summaries differ:\n{}\n{}", a.0, b.0);
    assert!(a.1 == b.1, "time series differ");
    assert!(a.2 == b.2, "events differ");
    assert!(a.3 == b.3, "links differ");
}
