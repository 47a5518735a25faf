//! Shared helpers of the sweep tests: a cheap fake backend with a known, monotone response
//! (for the plumbing: determinism, resume, merge, design search, estimators).
#![allow(dead_code)]

use cablesweep::output::{LinkRecord, Status, Summary};
use cablesweep::scenario::ValidScenario;
use cablesweep::state::Origin;
use cablesweep::sweep::{Backend, DeploymentResult, SweepSpec};
use cablesweep::Scenario;
use std::path::Path;
use std::time::Duration;

/// The paper example, as the base of the test sweeps.
pub const BASE: &str = include_str!("../../scenarios/paper-tbar4.toml");

/// Payout needed with an unlimited container (m) in the fake model.
pub fn fake_needed(s: &Scenario) -> f64 {
    let v = s.environment.wind.velocity();
    let wind = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    5.0 + 2.0 * wind + 10.0 / s.platform_c.tension_limit_n
}

/// A fake deployment: the container pays out up to the payout needed; whatever it lacks
/// raises the tension at Ĉ above T̄ (monotone in the container). Peak tension anywhere is
/// the tension at Ĉ plus a trajectory term. Wind above 45 m/s "fails".
pub fn fake_run(s: &Scenario) -> DeploymentResult {
    let tbar = s.platform_c.tension_limit_n;
    let container = s.platform_c.container_m;
    let needed = fake_needed(s);
    let payout = container.min(needed);
    let shortfall = needed - payout;
    let tension_c = tbar + 0.5 * shortfall;
    let amp = match &s.platform_p.track {
        cablesweep::scenario::Track::Sines { y_terms, .. } => {
            y_terms.first().map_or(0.0, |t| t.amplitude_m)
        }
        _ => 0.0,
    };
    let v = s.environment.wind.velocity();
    let wind = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let max_tension = tension_c + 0.01 * amp;
    let failed = wind > 45.0;
    DeploymentResult {
        summary: Summary {
            status: if failed { Status::Failed } else { Status::Ok },
            reason: if failed {
                "link capacity: fake, with a, comma and \"quotes\"".into()
            } else {
                String::new()
            },
            t_end_s: s.simulation.t_end_s,
            container_empty_s: (container < needed).then_some(1.0 + container / needed),
            payout_c_m: payout,
            links_c: (payout / s.platform_c.split_length_m).floor() as u32,
            max_tension_c_n: tension_c,
            max_tension_n: max_tension,
            steps: (needed * 10.0) as u64,
            wall_s: 0.123,
            ..Summary::default()
        },
        links: vec![LinkRecord {
            link_id: 0,
            origin: Origin::C,
            released_s: 0.0,
            length_m: 1.0,
            peak_tension_n: max_tension,
            peak_tension_s: 0.5,
            slack_s: 0.0,
        }],
    }
}

/// The fake backend; `delay` per deployment (for the kill test), `batch` per call.
pub struct FakeBackend {
    pub delay: Duration,
    pub batch: usize,
}

impl FakeBackend {
    pub fn new() -> FakeBackend {
        FakeBackend {
            delay: Duration::ZERO,
            batch: 1,
        }
    }
}

impl Backend for FakeBackend {
    fn name(&self) -> String {
        "fake".into()
    }
    fn batch_size(&self) -> usize {
        self.batch
    }
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult> {
        scenarios
            .iter()
            .map(|s| {
                if !self.delay.is_zero() {
                    std::thread::sleep(self.delay);
                }
                fake_run(s)
            })
            .collect()
    }
}

/// A sweep file around the inline paper example.
pub fn sweep_text(head: &str, params: &str) -> String {
    format!("{head}\n[base]\ninline = '''\n{BASE}\n'''\n\n{params}\n")
}

/// A Monte Carlo-style sweep with every distribution, a perturbation and wind speed + direction.
pub fn random_params() -> &'static str {
    r#"
[[parameter]]
path = "environment.wind.speed_mps"
distribution = "weibull"
scale = 25.0
shape = 2.0

[[parameter]]
path = "environment.wind.azimuth_deg"
distribution = "uniform"
min = 0.0
max = 360.0

[[parameter]]
path = "platform_c.tension_limit_n"
distribution = "lognormal"
median = 4.0
sigma = 0.3

[[parameter]]
path = "platform_p.track.y_terms.0.amplitude_m"
distribution = "normal"
mean = 0.0
std = 2.0
mode = "add"

[[parameter]]
path = "platform_c.split_length_m"
distribution = "choice"
values = [0.5, 1.0, 2.0]
weights = [1, 2, 1]

[[parameter]]
path = "cable.drag_normal"
distribution = "fixed"
value = 1.1
"#
}

pub fn spec(text: &str) -> SweepSpec {
    SweepSpec::from_toml_str(text, Path::new(".")).expect("valid sweep")
}

pub fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The pixels of the PNG at `path` within `tol` per channel of `rgb`.
pub fn pixels_of(path: &Path, rgb: [u8; 3], tol: u8) -> usize {
    pixels_below(path, 0, rgb, tol)
}

/// The pixels from row `y0` down of the PNG at `path` within `tol` per channel of `rgb`.
pub fn pixels_below(path: &Path, y0: u32, rgb: [u8; 3], tol: u8) -> usize {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    img.enumerate_pixels()
        .filter(|(_, y, p)| *y >= y0 && p.0.iter().zip(rgb).all(|(a, b)| a.abs_diff(b) <= tol))
        .count()
}

/// The size in pixels of the PNG at `path`.
pub fn png_size(path: &Path) -> (u32, u32) {
    image::image_dimensions(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The report's figures hold what they show: the histogram one panel per tension metric
/// with values (report.json's), each with its colour's bars (60 px of title + 210 px a
/// panel), the exceedance curves in their colours.
pub fn check_report_figures(dir: &Path) {
    use cablesweep::output::figure::{tint, CATEGORY_COLOURS};
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    let with_values = j["metric_order"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| j["metrics"][m.as_str().unwrap()]["n_values"].as_u64() > Some(0))
        .count();
    assert!(with_values > 0);
    let hist = dir.join("peak_tension_hist.png");
    assert_eq!(png_size(&hist), (900, 60 + 210 * with_values as u32));
    for c in &CATEGORY_COLOURS[..with_values] {
        let bars = tint(*c, 0.35);
        // whole bins are several pixels wide and tens high: hundreds of pixels (±2: an
        // opaque fill)
        assert!(
            pixels_of(&hist, [bars.0, bars.1, bars.2], 2) > 300,
            "no {bars:?} bars in {}",
            hist.display()
        );
    }
    let exc = dir.join("exceedance.png");
    let c = CATEGORY_COLOURS[0];
    // the first metric's 5 px curve across the figure (±40: its anti-aliased edge and the
    // band under it)
    assert!(
        pixels_of(&exc, [c.0, c.1, c.2], 40) > 300,
        "no {c:?} curve in exceedance.png"
    );
    // the scatter matrix: a 250 px panel per input and outcome, and every class that has
    // deployments has dots of its colour
    let m = &j["scatter_matrix"];
    let (nx, ny) = (
        m["inputs"].as_array().unwrap().len() as u32,
        m["outcomes"].as_array().unwrap().len() as u32,
    );
    let scatter = dir.join("scatter_matrix.png");
    assert_eq!(
        png_size(&scatter),
        ((90 + 250 * nx).max(900), 110 + 250 * ny)
    );
    use cablesweep::sweep::report::scatter::Outcome;
    let strength = m["strength_n"].as_f64();
    for o in Outcome::ALL {
        let n = m["counts"][o.words(strength)].as_u64().unwrap();
        let c = o.colour();
        // below the title and the legend row (~75 px): the panels' dots (~13 px each) or
        // crosses; the anti-aliased text makes greys of every level, so "none" is checked
        // for the coloured classes alone
        let px = pixels_below(&scatter, 90, [c.0, c.1, c.2], 10);
        let words = o.words(strength);
        assert!(n == 0 || px > 10, "{words}: {n} deployments, {px} pixels");
        assert!(
            n > 0 || o == Outcome::Held || px == 0,
            "{words}: none, {px} pixels"
        );
    }
}
