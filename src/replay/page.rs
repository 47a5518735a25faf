//! `replay.html`: one self-contained page (no network: three.js, the data and the app are
//! embedded, and a Content-Security-Policy forbids every fetch) that replays one or more runs
//! in 3-D: the cable coloured by link tension, Ĉ and P̄ with their tracks, the events, a time
//! slider, play/pause and orbit controls (assets/replay/, assets/three/).
//!
//! The data block holds per run: the cable frames ([`super::frames`], f32 little-endian in
//! base64), the platforms' tracks sampled from the model, the events and the tension series.

use super::frames::ReplayFrames;
use crate::model::Model;
use crate::output::Run;
use serde_json::{json, Value};
use std::io::Write;
use std::path::Path;

const THREE: &str = include_str!("../../assets/three/three.module.min.js");
const LINE_SEGMENTS_GEOMETRY: &str = include_str!("../../assets/three/LineSegmentsGeometry.js");
const LINE_MATERIAL: &str = include_str!("../../assets/three/LineMaterial.js");
const LINE_SEGMENTS2: &str = include_str!("../../assets/three/LineSegments2.js");
const ORBIT_CONTROLS: &str = include_str!("../../assets/three/OrbitControls.js");
const THREE_LICENSE: &str = include_str!("../../assets/three/LICENSE");
const APP_JS: &str = include_str!("../../assets/replay/replay.js");
const APP_CSS: &str = include_str!("../../assets/replay/replay.css");
const BODY: &str = include_str!("../../assets/replay/body.html");

/// Track samples per platform: a chord error of millimetres on the paper's 30 m orbit.
const TRACK_SAMPLES: usize = 800;
/// At most this many points of the tension series drawn under the slider.
const SERIES_POINTS: usize = 2_000;

/// Only the page's own inline code, blob: modules built from it and data: images; no request
/// can leave the page (a blocked one is reported as an error by the page itself).
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'unsafe-inline' blob:; \
     style-src 'unsafe-inline'; img-src data: blob:; connect-src 'none'";

/// One run on the page.
pub struct ReplayRun<'a> {
    pub label: String,
    pub model: &'a Model,
    pub run: &'a Run,
}

/// Little-endian f32 in standard base64.
fn base64_f32(values: impl Iterator<Item = f32>) -> String {
    let bytes: Vec<u8> = values.flat_map(f32::to_le_bytes).collect();
    crate::output::base64::encode(&bytes)
}

/// The time the run reached: its last frame, series row or event, or t_end when it recorded
/// nothing.
fn run_end_s(model: &Model, run: &Run) -> f64 {
    let last = [
        run.replay.t_s.last().copied(),
        run.timeseries.last().map(|r| r.t_s),
        run.events.last().map(|e| e.t_s),
        run.summary.fail_t_s,
    ]
    .into_iter()
    .flatten()
    .fold(f64::NEG_INFINITY, f64::max);
    if last.is_finite() {
        last
    } else {
        model.sim.t_end_s
    }
}

fn frames_json(f: &ReplayFrames) -> Value {
    json!({
        "interval_s": f.interval_s,
        "t_s": f.t_s,
        "start": f.start,
        "xyz_m": base64_f32(f.xyz.iter().flatten().copied()),
        "tension_n": base64_f32(f.tension_n.iter().copied()),
    })
}

/// Ĉ and P̄ sampled evenly over [0, end].
fn tracks_json(model: &Model, end_s: f64) -> (Value, Value) {
    let times: Vec<f64> = (0..=TRACK_SAMPLES)
        .map(|k| end_s * k as f64 / TRACK_SAMPLES as f64)
        .collect();
    let c = times.iter().map(|&t| model.c_path.eval(t).pos);
    let p = times
        .iter()
        .map(|&t| model.track.eval(model.release_param(t).0).pos);
    let enc = |pts: Vec<crate::trajectory::Vec3>| {
        json!({
            "t_s": times,
            "xyz_m": base64_f32(pts.iter().flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])),
        })
    };
    (enc(c.collect()), enc(p.collect()))
}

/// The grid rows of the time series (not the rows around events), thinned to at most
/// [`SERIES_POINTS`].
fn series_json(run: &Run) -> Value {
    let rows: Vec<_> = run
        .timeseries
        .iter()
        .filter(|r| r.event.is_empty())
        .collect();
    let stride = rows.len().div_ceil(SERIES_POINTS).max(1);
    let kept: Vec<_> = rows.iter().step_by(stride).collect();
    json!({
        "t_s": kept.iter().map(|r| r.t_s).collect::<Vec<_>>(),
        "tension_c_n": kept.iter().map(|r| r.tension_c_n).collect::<Vec<_>>(),
        "max_tension_n": kept.iter().map(|r| r.max_tension_n).collect::<Vec<_>>(),
        "payout_c_m": kept.iter().map(|r| r.payout_c_m).collect::<Vec<_>>(),
        "n_links": kept.iter().map(|r| r.n_links).collect::<Vec<_>>(),
    })
}

fn run_json(r: &ReplayRun) -> Value {
    let (model, run) = (r.model, r.run);
    let end_s = run_end_s(model, run);
    let (c_track, p_track) = tracks_json(model, end_s);
    let s = &run.summary;
    json!({
        "label": r.label,
        "scenario": model.scenario.name,
        "status": s.status.name(),
        "reason": s.reason,
        "end_s": end_s,
        "t_end_s": model.sim.t_end_s,
        "tension_limit_n": model.tension_limit,
        "container_m": model.container,
        "container_empty_s": s.container_empty_s,
        "max_tension_n": s.max_tension_n,
        "max_tension_c_n": s.max_tension_c_n,
        "snapshot_times_s": model.sim.snapshot_times_s.iter().filter(|&&t| t <= end_s).collect::<Vec<_>>(),
        "frames": frames_json(&run.replay),
        "c_track": c_track,
        "p_track": p_track,
        "events": run.events.iter().map(|e| json!({
            "t_s": e.t_s, "kind": e.kind, "n_links": e.n_links, "tension_c_n": e.tension_c_n,
        })).collect::<Vec<_>>(),
        "series": series_json(run),
    })
}

/// JSON text safe inside a `<script>` element: `<` only in strings, where `\u003c` means the
/// same, so neither `</script` nor `<!--` can occur.
fn json_script_safe(s: &str) -> String {
    s.replace('<', "\\u003c")
}

/// Whether code can sit verbatim inside a `<script>` element (the vendored modules and the
/// app are embedded unchanged: a test checks them).
fn script_embeddable(s: &str) -> bool {
    let lower = s.to_ascii_lowercase();
    !lower.contains("</script") && !lower.contains("<!--")
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page for `runs` under `title`.
pub fn replay_html(title: &str, runs: &[ReplayRun]) -> String {
    let mut page = Vec::with_capacity(THREE.len() + 200_000);
    write_html(&mut page, title, runs).expect("writing into a Vec does not fail");
    String::from_utf8(page).expect("the page is made of str pieces")
}

/// Writes the page piece by piece to `html` (the file, through a buffer: the 1.4 MB page is
/// not first built as a String, whose growth and copies were a third of the run's memcpy
/// page faults).
fn write_html(html: &mut impl Write, title: &str, runs: &[ReplayRun]) -> std::io::Result<()> {
    let data = json!({
        "title": title,
        "generator": format!("cablesweep {}", env!("CARGO_PKG_VERSION")),
        "runs": runs.iter().map(run_json).collect::<Vec<_>>(),
    });
    let modules = [
        ("three", THREE),
        ("LineSegmentsGeometry.js", LINE_SEGMENTS_GEOMETRY),
        ("LineMaterial.js", LINE_MATERIAL),
        ("LineSegments2.js", LINE_SEGMENTS2),
        ("OrbitControls.js", ORBIT_CONTROLS),
    ];
    html.write_all(
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n".as_bytes(),
    )?;
    writeln!(
        html,
        "<meta http-equiv=\"Content-Security-Policy\" content=\"{CONTENT_SECURITY_POLICY}\">"
    )?;
    html.write_all(
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n".as_bytes(),
    )?;
    writeln!(html, "<title>{} · replay</title>", html_escape(title))?;
    // the error hooks come first, so that the test (and a user) sees every error of the page
    html.write_all(
        "<script>window.replayErrors=[];\
         addEventListener('error',e=>replayErrors.push('error: '+(e.message||e.type)));\
         addEventListener('unhandledrejection',e=>replayErrors.push('unhandled rejection: '+e.reason));\
         document.addEventListener('securitypolicyviolation',e=>replayErrors.push('blocked: '+e.blockedURI+' ('+e.violatedDirective+')'));\
         {const ce=console.error;console.error=(...a)=>{replayErrors.push('console.error: '+a.join(' '));ce(...a);};}\
         </script>\n"
            .as_bytes(),
    )?;
    writeln!(html, "<style>\n{APP_CSS}</style>\n</head>\n<body>")?;
    html.write_all(BODY.replace("{{TITLE}}", &html_escape(title)).as_bytes())?;
    html.write_all("<script type=\"application/json\" id=\"replay-data\">".as_bytes())?;
    html.write_all(json_script_safe(&data.to_string()).as_bytes())?;
    html.write_all("</script>\n".as_bytes())?;
    for (name, text) in modules {
        write!(html, "<script type=\"text/plain\" data-module=\"{name}\">")?;
        debug_assert!(script_embeddable(text), "{name}");
        html.write_all(text.as_bytes())?;
        html.write_all("</script>\n".as_bytes())?;
    }
    html.write_all("<script type=\"text/plain\" id=\"three-license\">".as_bytes())?;
    html.write_all(THREE_LICENSE.as_bytes())?;
    html.write_all("</script>\n<script type=\"module\">\n".as_bytes())?;
    html.write_all(APP_JS.as_bytes())?;
    html.write_all("</script>\n</body>\n</html>\n".as_bytes())?;
    Ok(())
}

/// Writes [`replay_html`] to `path` (the same bytes, streamed).
pub fn write_replay(path: &Path, title: &str, runs: &[ReplayRun]) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::with_capacity(1 << 16, std::fs::File::create(path)?);
    write_html(&mut out, title, runs)?;
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_is_little_endian_base64() {
        // 1.0f32 is 0x3f800000: bytes 00 00 80 3f
        assert_eq!(base64_f32([1.0f32].into_iter()), "AACAPw==");
    }

    #[test]
    fn embedded_text_cannot_close_its_element() {
        let j = json_script_safe(r#"{"label":"a</script><!--"}"#);
        assert!(script_embeddable(&j));
        let back: serde_json::Value = serde_json::from_str(&j).unwrap();
        assert_eq!(back["label"], "a</script><!--");
        for (name, text) in [
            ("three", THREE),
            ("LineSegmentsGeometry", LINE_SEGMENTS_GEOMETRY),
            ("LineMaterial", LINE_MATERIAL),
            ("LineSegments2", LINE_SEGMENTS2),
            ("OrbitControls", ORBIT_CONTROLS),
            ("LICENSE", THREE_LICENSE),
            ("replay.js", APP_JS),
        ] {
            assert!(
                script_embeddable(text),
                "{name} cannot be embedded verbatim"
            );
        }
    }
}
