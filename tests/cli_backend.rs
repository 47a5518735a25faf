//! `cablesweep run --backend …/--precision …`: the GPU backend for a single run against the
//! CPU, a run's default (the CPU, no GPU probed), what `auto` chooses, and the choice's
//! errors and notes.
//!
//! The GPU tests skip without an adapter (`CABLESWEEP_REQUIRE_GPU=1` makes that a failure);
//! on lavapipe they are slow, so the deployment is 0.15 s of the paper example.

use cablesweep::backend::gpu::GpuContext;
use cablesweep::output::RUN_FILES;
use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_cablesweep");

/// lavapipe runs a dispatch on all cores: the GPU tests of this file take the adapter in
/// turn (concurrently they are ~10× slower).
static ADAPTER: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    ADAPTER.lock().unwrap_or_else(|e| e.into_inner())
}

mod common;

/// The shared context (`gpu_or_skip`), with both simulate variants compiled side by side
/// first on a CPU adapter (`common::kernel_cache`: this is the suite's first binary to run
/// the kernel).
fn gpu() -> Option<&'static GpuContext> {
    let ctx = cablesweep::backend::gpu::gpu_or_skip()?;
    common::kernel_cache::warm_simulate_kernels(ctx, BIN);
    Some(ctx)
}

const SHORT: &[&str] = &["--set", "simulation.t_end_s=0.15"];

fn run(out: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .arg("run")
        .arg("--out")
        .arg(out)
        .args(SHORT)
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn gpu_f64_run_matches_the_cpu() {
    let _turn = serial();
    if gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (g_out, c_out) = (dir.path().join("gpu"), dir.path().join("cpu"));
    let t0 = std::time::Instant::now();
    let g = run(&g_out, &["--backend", "gpu", "--precision", "f64"]);
    eprintln!("gpu run: {:.2} s", t0.elapsed().as_secs_f64());
    assert_eq!(g.status.code(), Some(0), "{}", stderr(&g));
    assert!(stderr(&g).contains("backend: gpu "), "{}", stderr(&g));
    assert!(
        String::from_utf8_lossy(&g.stdout).contains("status: ok"),
        "the human summary"
    );
    for f in RUN_FILES {
        assert!(g_out.join(f).is_file(), "{f} missing");
    }
    let c = run(&c_out, &["--backend", "cpu", "--quiet"]);
    assert_eq!(c.status.code(), Some(0), "{}", stderr(&c));

    let (gs, cs) = (summary(&g_out), summary(&c_out));
    assert_eq!(gs["status"], "ok", "{gs}");
    assert_eq!(gs["backend"], "gpu");
    assert_eq!(gs["precision"], "f64");
    assert_eq!(cs["backend"], "cpu");
    assert_eq!(cs["precision"], "f64");
    // The kernel and the CPU run the same algorithm in f64 and differ in the last bits
    // (lavapipe computes without fma, the kernel's math functions are its own), which moves
    // the accepted steps slightly: the metrics agree to the integration's accuracy, taken as
    // 100 × rtol relative (rtol = simulation.rtol, 1e-6 by default), with 100 × atol as the
    // floor for a value near zero (payout_c_m before payout starts).
    let (rtol, atol) = (100.0 * 1e-6, 100.0 * 1e-8);
    for key in ["payout_c_m", "t_end_s"] {
        let (a, b) = (cs[key].as_f64().unwrap(), gs[key].as_f64().unwrap());
        let err = (a - b).abs() / a.abs().max(b.abs()).max(atol / rtol);
        assert!(err <= rtol, "{key}: cpu {a} gpu {b} (rel {err:e})");
    }
    // the maxima: the CPU locates them on the dense output, the kernel takes them on the
    // output grid (issue 17 item 3, not yet in the kernel): the CPU's is at least the kernel's
    for key in ["max_tension_c_n", "max_tension_n"] {
        let (a, b) = (cs[key].as_f64().unwrap(), gs[key].as_f64().unwrap());
        assert!(a >= b * (1.0 - rtol), "{key}: cpu {a} < gpu {b}");
    }
    for key in ["links_c", "links_p", "n_links_end", "events"] {
        assert_eq!(cs[key], gs[key], "{key}");
    }
}

/// On a CPU adapter (lavapipe) `auto` runs the CPU engine and says why; on a real GPU it
/// takes the GPU.
#[test]
fn auto_says_what_it_chose() {
    let _turn = serial();
    let Some(ctx) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = run(
        &out,
        &["--backend", "auto", "--set", "simulation.t_end_s=0.05"],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let s = summary(&out);
    if ctx.report.is_cpu {
        assert!(
            err.contains("backend: auto → cpu (f64): only a CPU adapter ("),
            "{err}"
        );
        assert_eq!(s["backend"], "cpu");
    } else {
        assert!(err.contains("backend: auto → gpu "), "{err}");
        assert_eq!(s["backend"], "gpu");
    }
    // --quiet says nothing
    let o = run(&out, &["--quiet", "--check"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(!stderr(&o).contains("backend:"), "{}", stderr(&o));
}

/// Without `--backend` a run computes on the CPU, says so, and never opens Vulkan: the loader,
/// asked to log (`VK_LOADER_DEBUG=info`), prints its version when it is initialised, which
/// `--backend auto` (the control) shows it does here whenever an adapter can be opened.
#[test]
fn a_run_does_not_probe_unless_asked() {
    let _turn = serial();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let probe = |args: &[&str]| {
        Command::new(BIN)
            .args(["run", "--check"])
            .arg("--out")
            .arg(&out)
            .args(args)
            .env("VK_LOADER_DEBUG", "info")
            .output()
            .unwrap()
    };
    const LOADER: &str = "Vulkan Loader";
    let o = probe(&[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("backend: cpu (f64)"), "{err}");
    assert!(
        !err.contains(LOADER),
        "the default run probed Vulkan: {err}"
    );
    assert!(!err.contains("auto →"), "{err}");
    // --precision f64 is the CPU's own precision: no probe either
    let err = stderr(&probe(&["--precision", "f64"]));
    assert!(!err.contains(LOADER), "{err}");
    assert!(err.contains("backend: cpu (f64)"), "{err}");
    // --quiet: nothing on stderr
    let o = probe(&["--quiet"]);
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    if gpu().is_none() {
        return;
    }
    // the control: asked (auto, or f32, a GPU-only option), the run opens Vulkan
    for args in [&["--backend", "auto"][..], &["--precision", "f32"][..]] {
        let o = probe(args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.contains(LOADER), "{args:?} did not probe: {err}");
        assert!(err.contains("backend: auto → "), "{args:?}: {err}");
    }
}

/// `--precision f32` without `--backend` asks for the GPU: it probes as `auto` and, with no
/// adapter, runs on the CPU with the note.
#[test]
fn f32_without_a_backend_probes_as_auto() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .args(["run", "--check", "--precision", "f32"])
        .arg("--out")
        .arg(dir.path().join("out"))
        .env("WGPU_BACKEND", "gl")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("backend: auto → cpu (f64): no GPU adapter ("),
        "{err}"
    );
    assert!(err.contains("--precision f32 is ignored"), "{err}");
}

/// No adapter (this build has only wgpu's Vulkan backend, so `WGPU_BACKEND=gl` finds none):
/// `auto` falls back to the CPU and says so; `gpu` is an error (tests/cli_errors.rs).
#[test]
fn auto_without_an_adapter_runs_the_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .args(["run", "--check", "--backend", "auto"])
        .arg("--out")
        .arg(dir.path().join("out"))
        .env("WGPU_BACKEND", "gl")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("backend: auto → cpu (f64): no GPU adapter ("),
        "{err}"
    );
}

/// `--precision f32` where the CPU runs: a note for `run` (exit 0), a usage error naming
/// `--precision` for a sweep (exit 2).
#[test]
fn f32_on_the_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .args(["run", "--check", "--backend", "cpu", "--precision", "f32"])
        .arg("--out")
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("note: the CPU backend runs in f64; --precision f32 is ignored"),
        "{}",
        stderr(&o)
    );

    let sweep = dir.path().join("s.sweep.toml");
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-tbar4.toml");
    std::fs::write(
        &sweep,
        format!(
            "samples = 1\nseed = 1\n[base]\npath = {:?}\n[[parameter]]\npath = \"environment.wind.speed_mps\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 1.0\n",
            base.display().to_string()
        ),
    )
    .unwrap();
    let out = dir.path().join("sweep-out");
    let o = Command::new(BIN)
        .arg("sweep")
        .arg(&sweep)
        .arg("--out")
        .arg(&out)
        .args(["--backend", "cpu", "--precision", "f32", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("`--precision`"), "{}", stderr(&o));
    assert!(!out.join("results.csv").exists());
}

/// On llvmpipe the binary asks for 128-bit vectors (`LLVMPIPE_WIDTH_ENV`: the kernel runs one
/// lane there, and 8 were compiled), and a width the environment gives wins. The adapter's
/// name says the width llvmpipe took; `--check` opens the adapter without compiling.
#[test]
fn llvmpipe_runs_at_128_bits_unless_the_environment_says_otherwise() {
    use cablesweep::backend::gpu::{LLVMPIPE_WIDTH_BITS, LLVMPIPE_WIDTH_ENV};
    let _turn = serial();
    let Some(ctx) = gpu() else { return };
    if !ctx.report.name.contains("llvmpipe") {
        return;
    }
    let backend_line = |width: Option<&str>| {
        let mut cmd = Command::new(BIN);
        cmd.args(["run", "--check", "--backend", "gpu"]);
        match width {
            Some(w) => cmd.env(LLVMPIPE_WIDTH_ENV, w),
            None => cmd.env_remove(LLVMPIPE_WIDTH_ENV),
        };
        let o = cmd.output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{err}");
        err.lines()
            .find(|l| l.starts_with("backend: gpu "))
            .unwrap_or_else(|| panic!("no backend line: {err}"))
            .to_owned()
    };
    let default = backend_line(None);
    assert!(
        default.contains(&format!("{LLVMPIPE_WIDTH_BITS} bits")),
        "{default}"
    );
    let told = backend_line(Some("256"));
    assert!(told.contains("256 bits"), "{told}");
}

/// Issue 22, defect 11: on a CPU adapter (lavapipe) the first compile of the kernel took
/// minutes with nothing said. It is announced on stderr before the compile (and its time
/// after); once this machine has compiled it (cablesweep's mark in `CABLESWEEP_CACHE_DIR`),
/// nothing is said. A real GPU compiles in seconds: nothing is said there.
#[test]
fn a_kernel_compile_on_a_cpu_adapter_is_announced_once() {
    let _turn = serial();
    let Some(ctx) = gpu() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let run_in = |name: &str| {
        Command::new(BIN)
            .arg("run")
            .arg("--out")
            .arg(dir.path().join(name))
            .args(SHORT)
            .args(["--backend", "gpu", "--precision", "f64"])
            .env("CABLESWEEP_CACHE_DIR", &cache)
            .output()
            .unwrap()
    };
    let first = run_in("first");
    let err = stderr(&first);
    assert_eq!(first.status.code(), Some(0), "{err}");
    let note = err.find("note: compiling the GPU kernel `simulate");
    if !ctx.report.is_cpu {
        assert!(note.is_none(), "{err}");
        return;
    }
    let note = note.unwrap_or_else(|| panic!("no compile note: {err}"));
    let done = err.find("compiled in").expect("the compile's time");
    assert!(note < done, "{err}");
    assert!(err.contains("takes minutes"), "{err}");
    let second = run_in("second");
    let err2 = stderr(&second);
    assert_eq!(second.status.code(), Some(0), "{err2}");
    assert!(!err2.contains("note: compiling"), "said again: {err2}");
}
