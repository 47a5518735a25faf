//! Every buffer binding of every kernel, declared once, by name: the WGSL declarations
//! (`@group(g) @binding(i) var<…> name: type;`) are generated from these tables into the
//! composed kernels (a file says `#import bindings_SET`), the pipelines' bind group layouts are
//! built from the same tables, and the host binds each buffer by its name
//! ([`super::GpuContext::bind_named`]), so no index is written twice and an unknown or missing
//! name is an error, not a buffer in the wrong slot.

use super::GpuError;

/// How a kernel may use a binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    Uniform,
    Read,
    ReadWrite,
    /// `read` in a kernel without `SIMULATE`, `read_write` in one with it (dynamics.wgsl's
    /// discrete state, link data and y, which the simulate kernel's driver updates).
    ReadUnlessSimulate,
}

/// One binding: its slot, its WGSL name and type, and a comment for the generated declaration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    pub group: u32,
    pub index: u32,
    pub name: &'static str,
    pub access: Access,
    pub ty: &'static str,
    /// A comment written above the declaration ("" for none).
    pub doc: &'static str,
}

/// The bindings one WGSL file declares (by `#import bindings_NAME`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BindingSet {
    pub name: &'static str,
    pub bindings: &'static [Binding],
}

/// A table: `group index name Access "type" ["comment"];` per binding.
macro_rules! set {
    ($set:literal: $($g:literal $i:literal $name:ident $access:ident $ty:literal $($doc:literal)?;)*) => {
        BindingSet {
            name: $set,
            bindings: &[$(Binding {
                group: $g,
                index: $i,
                name: stringify!($name),
                access: Access::$access,
                ty: $ty,
                doc: concat!("" $(, $doc)?),
            },)*],
        }
    };
}

/// trajectory.wgsl: the coefficient pools (src/backend/gpu/layout.rs packs them).
pub const TRAJECTORY: BindingSet = set!("trajectory":
    0 0 profiles Read "array<ProfileCoeffs>";
    0 1 splines Read "array<SplineCoeffs>";
    0 2 paths Read "array<PathCoeffs>";
    0 3 tracks Read "array<TrackCoeffs>";
);

/// dynamics.wgsl: the batch, its deployments, y in and dy out, the workspace.
pub const DYNAMICS: BindingSet = set!("dynamics":
    1 0 dims Uniform "Dims";
    1 1 deployments ReadUnlessSimulate "array<DeploymentCoeffs>";
    1 2 link_data ReadUnlessSimulate "array<Real>"
        "per link k: [(3k + 0) * n + d] length, (3k + 1) mass, (3k + 2) drag_length";
    1 3 y_in ReadUnlessSimulate "array<Real>";
    1 4 dy_out ReadWrite "array<Real>";
    1 5 ws ReadWrite "array<Real>";
    1 6 info_out ReadWrite "array<EvalInfo>";
    1 7 winds Read "array<WindCoeffs>" "the wind fields (wind.wgsl, src/backend/gpu/wind.rs)";
);

/// simulate.wgsl: the driver's constants, parameters, state and outputs.
pub const SIMULATE: BindingSet = set!("simulate":
    2 0 consts Uniform "SimConstants";
    2 1 params Read "array<SimParams>";
    2 2 sample_times Read "array<Real>";
    2 3 sreal ReadWrite "array<Real>";
    2 4 suint ReadWrite "array<u32>";
    2 5 event_log ReadWrite "array<Real>";
    2 6 link_records ReadWrite "array<Real>"
        "per link (moved with the links at a split): LR_* slots, as the CPU's `Link` fields";
    2 7 series ReadWrite "array<Real>"
        "with consts.record_series: SERIES_FIELDS per output-grid sample";
    2 8 driver ReadWrite "array<DriverState>"
        "the driver's state of an unfinished pass, saved when a dispatch stops inside it";
    2 9 line_nodes ReadWrite "array<Real>" "the elastic line's per-node data (elastic_line.wgsl)";
    2 10 phase_trace ReadWrite "array<Real>"
        "with consts.trace_capacity: TRACE_FIELDS per phase entered (`trace_phase`)";
);

/// kernel_math.wgsl (tests/gpu_math.rs).
pub const KERNEL_MATH: BindingSet = set!("kernel_math":
    0 0 math_input Read "array<Real>";
    0 1 math_output ReadWrite "array<Real>";
);

/// kernel_trajectory.wgsl (tests/gpu_trajectory.rs).
pub const KERNEL_TRAJECTORY: BindingSet = set!("kernel_trajectory":
    1 0 query_head Read "array<u32>";
    1 1 query_args Read "array<Real>";
    1 2 query_out ReadWrite "array<Real>";
);

/// kernel_wind.wgsl (tests/gpu_wind.rs).
pub const KERNEL_WIND: BindingSet = set!("kernel_wind":
    0 0 winds Read "array<WindCoeffs>";
    0 1 wind_query_field Read "array<u32>";
    0 2 wind_query_args Read "array<Real>";
    0 3 wind_query_out ReadWrite "array<Real>";
);

/// kernel_integrate.wgsl and kernel_events.wgsl (tests/gpu_stages.rs).
pub const KERNEL_STAGES: BindingSet = set!("kernel_stages":
    3 0 stage_op Read "array<u32>";
    3 1 stage_args Read "array<Real>";
    3 2 stage_out ReadWrite "array<Real>";
);

/// kernel_dynamics_parts.wgsl (tests/gpu_dynamics_parts.rs).
pub const KERNEL_DYNAMICS_PARTS: BindingSet = set!("kernel_dynamics_parts":
    2 0 part_op Read "array<u32>";
    2 1 part_args Read "array<Real>";
    2 2 part_out ReadWrite "array<Real>";
    2 3 part_links_in Read "array<Real>"
        "per case d and link k < max_links, at DP_LINK_IN (d max_links + k): force xyz, rod term";
    2 4 part_links_out ReadWrite "array<Real>"
        "at DP_LINK_OUT (d max_links + k): force, rod, ws_t0, ws_ts, tridiagonal rhs, ws_wind";
);

/// Every set, by the name its `#import bindings_NAME` uses.
pub const ALL_SETS: &[&BindingSet] = &[
    &TRAJECTORY,
    &DYNAMICS,
    &SIMULATE,
    &KERNEL_MATH,
    &KERNEL_TRAJECTORY,
    &KERNEL_WIND,
    &KERNEL_STAGES,
    &KERNEL_DYNAMICS_PARTS,
];

/// The prefix of the generated modules' import names.
pub const IMPORT_PREFIX: &str = "bindings_";

impl Access {
    fn wgsl(self) -> &'static str {
        match self {
            Access::Uniform => "uniform",
            Access::Read => "storage, read",
            Access::ReadWrite => "storage, read_write",
            Access::ReadUnlessSimulate => unreachable!("written as an #ifdef"),
        }
    }

    /// Whether a kernel with (`simulate`) or without `SIMULATE` may only read it.
    pub fn read_only(self, simulate: bool) -> bool {
        match self {
            Access::Uniform | Access::Read => true,
            Access::ReadWrite => false,
            Access::ReadUnlessSimulate => !simulate,
        }
    }
}

impl Binding {
    /// Its entry in a bind group layout, for a kernel with (`simulate`) or without `SIMULATE`.
    pub fn layout_entry(&self, simulate: bool) -> wgpu::BindGroupLayoutEntry {
        let ty = match self.access {
            Access::Uniform => wgpu::BufferBindingType::Uniform,
            a => wgpu::BufferBindingType::Storage {
                read_only: a.read_only(simulate),
            },
        };
        wgpu::BindGroupLayoutEntry {
            binding: self.index,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }
    }
}

fn declaration(out: &mut String, b: &Binding, access: Access) {
    use std::fmt::Write;
    writeln!(
        out,
        "@group({}) @binding({}) var<{}> {}: {};",
        b.group,
        b.index,
        access.wgsl(),
        b.name,
        b.ty
    )
    .unwrap();
}

impl BindingSet {
    /// The WGSL text `#import bindings_NAME` inserts.
    pub fn wgsl(&self) -> String {
        let mut out = header(self.name) + "\n";
        for b in self.bindings {
            if !b.doc.is_empty() {
                out.push_str(&format!("// {}\n", b.doc));
            }
            if b.access == Access::ReadUnlessSimulate {
                out.push_str("#ifdef SIMULATE\n");
                declaration(&mut out, b, Access::ReadWrite);
                out.push_str("#else\n");
                declaration(&mut out, b, Access::Read);
                out.push_str("#endif\n");
            } else {
                declaration(&mut out, b, b.access);
            }
        }
        out
    }
}

/// The generated text of the module `name` (`bindings_SET`), if it is one.
pub fn generated(name: &str) -> Option<&'static str> {
    static TEXTS: std::sync::OnceLock<Vec<(String, String)>> = std::sync::OnceLock::new();
    let texts = TEXTS.get_or_init(|| {
        ALL_SETS
            .iter()
            .map(|s| (format!("{IMPORT_PREFIX}{}", s.name), s.wgsl()))
            .collect()
    });
    texts
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, t)| t.as_str())
}

/// The bindings of `sets` by group: `out[g]` lists group g's (empty for a gap), each group
/// sorted by index. A name or slot used twice is an error.
pub fn by_group(sets: &[&BindingSet]) -> Result<Vec<Vec<Binding>>, GpuError> {
    let mut groups: Vec<Vec<Binding>> = vec![];
    for s in sets {
        for b in s.bindings {
            let clash = groups
                .iter()
                .flatten()
                .find(|o| o.name == b.name || (o.group, o.index) == (b.group, b.index));
            if let Some(o) = clash {
                return Err(GpuError::Shader {
                    label: s.name.into(),
                    message: format!(
                        "binding `{}` (group {}, binding {}) clashes with `{}` (group {}, binding {})",
                        b.name, b.group, b.index, o.name, o.group, o.index
                    ),
                });
            }
            let g = b.group as usize;
            if groups.len() <= g {
                groups.resize(g + 1, vec![]);
            }
            groups[g].push(*b);
        }
    }
    for g in &mut groups {
        g.sort_by_key(|b| b.index);
    }
    Ok(groups)
}

/// The sets whose generated text `source` (a composed kernel) holds, by their header line.
pub fn sets_in(source: &str) -> Vec<&'static BindingSet> {
    ALL_SETS
        .iter()
        .copied()
        .filter(|s| source.lines().any(|l| l == header(s.name)))
        .collect()
}

fn header(name: &str) -> String {
    format!(
        "// generated from src/backend/gpu/bindings.rs `{}`: not a file",
        name.to_uppercase()
    )
}
