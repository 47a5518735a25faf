//! Instance, adapter and device for the WGSL kernels, with a report of what the adapter is
//! (a real GPU, or a CPU implementation such as Mesa's lavapipe), and small helpers to create
//! storage buffers, build compute pipelines (validation errors captured, never a panic) and
//! run one dispatch.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

use super::bindings;
use super::error::GpuError;
use super::layout::Precision;
use super::shader::{compose, Kernel};

/// What the adapter is.
#[derive(Debug, Clone, PartialEq)]
pub struct AdapterReport {
    pub name: String,
    pub device_type: wgpu::DeviceType,
    pub backend: wgpu::Backend,
    pub driver: String,
    pub driver_info: String,
    /// A CPU implementation (lavapipe/llvmpipe: `DeviceType::Cpu`).
    pub is_cpu: bool,
    /// `Features::SHADER_F64` was offered and requested.
    pub shader_f64: bool,
}

impl std::fmt::Display for AdapterReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({:?}, {:?}, driver {} {}; f64 {})",
            self.name,
            self.device_type,
            self.backend,
            self.driver,
            self.driver_info,
            if self.shader_f64 { "yes" } else { "no" }
        )
    }
}

/// A compute pipeline and the bindings its layout was made from (`bindings.rs`, grouped by
/// [`bindings::by_group`]), which [`GpuContext::bind_named`] fills by name.
pub struct Pipeline {
    pub pipeline: wgpu::ComputePipeline,
    pub groups: Vec<Vec<bindings::Binding>>,
    pub label: String,
}

impl Pipeline {
    /// Sets this pipeline and its bind groups (from [`GpuContext::bind_named`]) on `pass`.
    pub fn set_in(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        bind_groups: &[Option<wgpu::BindGroup>],
    ) {
        pass.set_pipeline(&self.pipeline);
        for (g, bg) in bind_groups.iter().enumerate() {
            if let Some(bg) = bg {
                pass.set_bind_group(g as u32, bg, &[]);
            }
        }
    }
}

/// An opened device.
#[derive(Debug, Clone)]
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub report: AdapterReport,
}

/// libwayland prints harmless errors when `XDG_RUNTIME_DIR` is unset: point it at a private
/// 0700 directory (only when unset; once per process).
pub fn ensure_xdg_runtime_dir() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
            return;
        }
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        let uid = std::fs::metadata("/proc/self")
            .map(|m| m.uid())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!("cablesweep-xdg-{uid}"));
        if std::fs::create_dir_all(&dir).is_ok()
            && std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_ok()
        {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    });
}

/// llvmpipe's (lavapipe's) SIMD width: its compute kernels are compiled for its widest vectors
/// (8 lanes of 32 bits with AVX2), but on a CPU adapter the simulate kernel runs one invocation
/// per workgroup (`simulate::workgroup_size`), so one lane is live. At 128 bits (4 lanes, SSE)
/// its runs took 0.62× the time and its compiles no longer (docs/performance.md, "The suite on
/// lavapipe"). Mesa's disk cache keys llvmpipe's code by the CPU features it uses, which 128
/// bits turns down, so the widths never share entries. A real GPU ignores it.
pub const LLVMPIPE_WIDTH_ENV: &str = "LP_NATIVE_VECTOR_WIDTH";
pub const LLVMPIPE_WIDTH_BITS: &str = "128";

/// Sets [`LLVMPIPE_WIDTH_ENV`] to [`LLVMPIPE_WIDTH_BITS`] before Vulkan is loaded, only when
/// unset (the environment's own value wins; once per process).
pub fn ensure_llvmpipe_width() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os(LLVMPIPE_WIDTH_ENV).is_none() {
            std::env::set_var(LLVMPIPE_WIDTH_ENV, LLVMPIPE_WIDTH_BITS);
        }
    });
}

/// Whether a pipeline compile on a CPU adapter is announced on stderr (the command line
/// turns it on unless `--quiet`; the library is silent by default).
static COMPILE_NOTES: AtomicBool = AtomicBool::new(false);

/// Turns the compile notes of [`GpuContext::compute_pipeline_with`] on or off.
pub fn announce_compiles(on: bool) {
    COMPILE_NOTES.store(on, Ordering::Relaxed);
}

/// Where cablesweep remembers the kernels this machine has compiled on a CPU adapter:
/// `$CABLESWEEP_CACHE_DIR`, else `$XDG_CACHE_HOME/cablesweep`, else `~/.cache/cablesweep`.
fn compile_marks_dir() -> Option<std::path::PathBuf> {
    let env = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
    env("CABLESWEEP_CACHE_DIR")
        .map(std::path::PathBuf::from)
        .or_else(|| env("XDG_CACHE_HOME").map(|d| std::path::Path::new(&d).join("cablesweep")))
        .or_else(|| env("HOME").map(|h| std::path::Path::new(&h).join(".cache/cablesweep")))
        .map(|d| d.join("compiled-kernels"))
}

/// The mark of one compile: the source, entry, constants and driver (Mesa's shader cache is
/// keyed by as much).
fn compile_mark(
    report: &AdapterReport,
    source: &str,
    entry: &str,
    constants: &[(&str, f64)],
) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for part in [
        report.name.as_str(),
        report.driver.as_str(),
        report.driver_info.as_str(),
        entry,
        source,
    ] {
        h.update(part.as_bytes());
        h.update([0]);
    }
    for (k, v) in constants {
        h.update(k.as_bytes());
        h.update(v.to_le_bytes());
    }
    h.finalize()
        .iter()
        .take(16)
        .map(|b| format!("{b:02x}"))
        .collect()
}

impl GpuContext {
    /// Opens the preferred adapter (`WGPU_BACKEND` honoured), requesting `SHADER_F64` when it
    /// is offered and the adapter's own limits.
    pub fn new() -> Result<GpuContext, GpuError> {
        pollster::block_on(Self::new_async())
    }

    pub async fn new_async() -> Result<GpuContext, GpuError> {
        ensure_xdg_runtime_dir();
        ensure_llvmpipe_width();
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            })
            .await
            .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let shader_f64 = adapter.features().contains(wgpu::Features::SHADER_F64);
        let required_features = if shader_f64 {
            wgpu::Features::SHADER_F64
        } else {
            wgpu::Features::empty()
        };
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("cablesweep"),
                required_features,
                required_limits: adapter.limits(),
                ..Default::default()
            })
            .await
            .map_err(|e| GpuError::RequestDevice(e.to_string()))?;
        let report = AdapterReport {
            name: info.name.clone(),
            device_type: info.device_type,
            backend: info.backend,
            driver: info.driver.clone(),
            driver_info: info.driver_info.clone(),
            is_cpu: info.device_type == wgpu::DeviceType::Cpu,
            shader_f64,
        };
        Ok(GpuContext {
            adapter,
            device,
            queue,
            report,
        })
    }

    /// A shared context for the whole process (tests, sweeps): opened once.
    pub fn shared() -> Result<&'static GpuContext, GpuError> {
        static SHARED: OnceLock<Result<GpuContext, GpuError>> = OnceLock::new();
        SHARED
            .get_or_init(GpuContext::new)
            .as_ref()
            .map_err(|e| e.clone())
    }

    /// A discrete or integrated GPU (not a CPU implementation, not a virtual one).
    pub fn is_real_gpu(&self) -> bool {
        matches!(
            self.report.device_type,
            wgpu::DeviceType::DiscreteGpu | wgpu::DeviceType::IntegratedGpu
        )
    }

    pub fn supports(&self, precision: Precision) -> bool {
        precision == Precision::F32 || self.report.shader_f64
    }

    /// Composes `kernel` for `precision`, validates the module with naga, then creates the
    /// shader module and the compute pipeline for `entry` inside a validation error scope.
    pub fn compute_pipeline(
        &self,
        label: &str,
        kernel: &Kernel,
        precision: Precision,
        entry: &str,
    ) -> Result<Pipeline, GpuError> {
        self.compute_pipeline_with(label, kernel, precision, entry, &[])
    }

    /// As [`Self::compute_pipeline`], with values for the shader's `override` constants.
    pub fn compute_pipeline_with(
        &self,
        label: &str,
        kernel: &Kernel,
        precision: Precision,
        entry: &str,
        constants: &[(&str, f64)],
    ) -> Result<Pipeline, GpuError> {
        if !self.supports(precision) {
            return Err(GpuError::NoF64(self.report.name.clone()));
        }
        let source = compose(kernel, precision)?;
        super::shader::validate(label, &source, precision)?;
        // A CPU implementation (lavapipe) compiles a large kernel for minutes the first time
        // (Mesa caches it afterwards): say so before the wait, not after.
        let mark = (self.report.is_cpu && COMPILE_NOTES.load(Ordering::Relaxed))
            .then(compile_marks_dir)
            .flatten()
            .map(|d| d.join(compile_mark(&self.report, &source, entry, constants)));
        let announced = match &mark {
            Some(m) if !m.exists() => {
                eprintln!(
                    "note: compiling the GPU kernel `{label}` on {} (a CPU implementation of Vulkan): the first compile takes minutes on a few cores; later runs reuse Mesa's shader cache",
                    self.report.name
                );
                true
            }
            _ => false,
        };
        // the layout from the binding tables the composed source imports (bindings.rs), not
        // derived from the entry point's use: the host binds every buffer by name
        let groups = bindings::by_group(&bindings::sets_in(&source))?;
        let simulate = kernel.defines.contains(&"SIMULATE");
        let t0 = std::time::Instant::now();
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let group_layouts: Vec<Option<wgpu::BindGroupLayout>> = groups
            .iter()
            .map(|g| {
                (!g.is_empty()).then(|| {
                    let entries: Vec<wgpu::BindGroupLayoutEntry> =
                        g.iter().map(|b| b.layout_entry(simulate)).collect();
                    self.device
                        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                            label: Some(label),
                            entries: &entries,
                        })
                })
            })
            .collect();
        let layout_refs: Vec<Option<&wgpu::BindGroupLayout>> =
            group_layouts.iter().map(|l| l.as_ref()).collect();
        let layout = self
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &layout_refs,
                immediate_size: 0,
            });
        let module = self
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
        let pipeline = self
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants,
                    ..Default::default()
                },
                cache: None,
            });
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Shader {
                label: label.to_string(),
                message: err.to_string(),
            });
        }
        if let Some(m) = &mark {
            if announced {
                eprintln!(
                    "note: kernel `{label}` compiled in {:.0} s",
                    t0.elapsed().as_secs_f64()
                );
            }
            // best effort: without the mark the next run only says the note again
            if let Some(d) = m.parent() {
                let _ = std::fs::create_dir_all(d).and_then(|_| std::fs::write(m, label));
            }
        }
        Ok(Pipeline {
            pipeline,
            groups,
            label: label.to_string(),
        })
    }

    /// A storage buffer holding `bytes` (at least 4 bytes: empty pools are padded).
    pub fn storage_buffer(&self, label: &str, bytes: &[u8], copy_src: bool) -> wgpu::Buffer {
        use wgpu::util::DeviceExt;
        let mut usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        if copy_src {
            usage |= wgpu::BufferUsages::COPY_SRC;
        }
        let padded;
        let contents = if bytes.len() < 16 {
            padded = {
                let mut v = bytes.to_vec();
                v.resize(16, 0);
                v
            };
            &padded[..]
        } else {
            bytes
        };
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
    }

    /// The trajectory pools' buffers (`TrajectoryPool::to_bytes`), named by their bindings
    /// (`bindings::TRAJECTORY`: profiles, splines, paths, tracks).
    pub fn trajectory_buffers(
        &self,
        pool: &super::layout::TrajectoryPool,
        precision: Precision,
    ) -> Vec<(&'static str, wgpu::Buffer)> {
        pool.to_bytes(precision)
            .iter()
            .zip(bindings::TRAJECTORY.bindings)
            .map(|(bytes, b)| (b.name, self.storage_buffer(b.name, bytes, false)))
            .collect()
    }

    /// A zeroed output storage buffer of `size` bytes.
    pub fn output_buffer(&self, label: &str, size: u64) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16),
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// A uniform buffer holding `bytes`.
    pub fn uniform_buffer(&self, label: &str, bytes: &[u8]) -> wgpu::Buffer {
        use wgpu::util::DeviceExt;
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            })
    }

    /// One dispatch of `pipeline` with its buffers bound by name ([`Self::bind_named`]), then
    /// a copy of `output` back to the host.
    pub fn dispatch_and_read(
        &self,
        pipeline: &Pipeline,
        buffers: &[(&str, &wgpu::Buffer)],
        workgroups: u32,
        output: &wgpu::Buffer,
    ) -> Result<Vec<u8>, GpuError> {
        Ok(self
            .dispatch_and_read_many(pipeline, buffers, workgroups, &[output])?
            .remove(0))
    }

    /// The bind groups of `pipeline`, each binding given the buffer of its name
    /// (bindings.rs): a name the kernel does not declare, or a binding left without a
    /// buffer, is an error naming it.
    pub fn bind_named(
        &self,
        pipeline: &Pipeline,
        buffers: &[(&str, &wgpu::Buffer)],
    ) -> Result<Vec<Option<wgpu::BindGroup>>, GpuError> {
        let err = |message: String| GpuError::Shader {
            label: pipeline.label.clone(),
            message,
        };
        let declared = |name: &str| pipeline.groups.iter().flatten().any(|b| b.name == name);
        if let Some((name, _)) = buffers.iter().find(|(n, _)| !declared(n)) {
            return Err(err(format!("the kernel declares no binding `{name}`")));
        }
        pipeline
            .groups
            .iter()
            .enumerate()
            .map(|(g, group)| {
                if group.is_empty() {
                    return Ok(None);
                }
                let entries = group
                    .iter()
                    .map(|b| {
                        let (_, buf) =
                            buffers.iter().find(|(n, _)| *n == b.name).ok_or_else(|| {
                                err(format!("no buffer for the binding `{}`", b.name))
                            })?;
                        Ok(wgpu::BindGroupEntry {
                            binding: b.index,
                            resource: buf.as_entire_binding(),
                        })
                    })
                    .collect::<Result<Vec<_>, GpuError>>()?;
                Ok(Some(self.device.create_bind_group(
                    &wgpu::BindGroupDescriptor {
                        label: Some(&pipeline.label),
                        layout: &pipeline.pipeline.get_bind_group_layout(g as u32),
                        entries: &entries,
                    },
                )))
            })
            .collect()
    }

    /// [`GpuContext::dispatch_and_read`] reading back several buffers.
    pub fn dispatch_and_read_many(
        &self,
        pipeline: &Pipeline,
        buffers: &[(&str, &wgpu::Buffer)],
        workgroups: u32,
        outputs: &[&wgpu::Buffer],
    ) -> Result<Vec<Vec<u8>>, GpuError> {
        let dev_err = |stage: &str, message: String| GpuError::Device {
            stage: stage.to_string(),
            message,
        };
        let bind_groups = self.bind_named(pipeline, buffers)?;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let staging: Vec<wgpu::Buffer> = outputs
            .iter()
            .map(|o| {
                self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size: o.size(),
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            })
            .collect();
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pipeline.set_in(&mut pass, &bind_groups);
            pass.dispatch_workgroups(workgroups.max(1), 1, 1);
        }
        for (o, s) in outputs.iter().zip(&staging) {
            encoder.copy_buffer_to_buffer(o, 0, s, 0, o.size());
        }
        self.queue.submit([encoder.finish()]);
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(dev_err("dispatch", err.to_string()));
        }
        let mut receivers = vec![];
        for s in &staging {
            let (tx, rx) = std::sync::mpsc::channel();
            s.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
            receivers.push(rx);
        }
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| dev_err("poll", e.to_string()))?;
        let mut out = vec![];
        for (s, rx) in staging.iter().zip(receivers) {
            rx.recv()
                .map_err(|e| dev_err("map", e.to_string()))?
                .map_err(|e| dev_err("map", e.to_string()))?;
            let bytes = s
                .slice(..)
                .get_mapped_range()
                .map_err(|e| dev_err("map", e.to_string()))?
                .to_vec();
            s.unmap();
            out.push(bytes);
        }
        Ok(out)
    }
}

/// Environment variable that turns "no adapter" from a skip into a test failure.
pub const REQUIRE_GPU_ENV: &str = "CABLESWEEP_REQUIRE_GPU";

/// For GPU tests: the shared context, or `None` (after printing why) when there is no adapter
/// and `CABLESWEEP_REQUIRE_GPU` is not `1`. With `CABLESWEEP_REQUIRE_GPU=1` a missing adapter
/// panics, failing the test.
pub fn gpu_or_skip() -> Option<&'static GpuContext> {
    match GpuContext::shared() {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            if std::env::var(REQUIRE_GPU_ENV).as_deref() == Ok("1") {
                panic!("{REQUIRE_GPU_ENV}=1 but no usable GPU adapter: {e}");
            }
            eprintln!(
                "skipping: no GPU adapter; install mesa-vulkan-drivers libvulkan1 (or set {REQUIRE_GPU_ENV}=1 to make this an error) [{e}]"
            );
            None
        }
    }
}
