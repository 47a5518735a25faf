//! WGSL `WindCoeffs` (shaders/wind.wgsl): one deployment's wind field (`crate::wind`) packed
//! for the kernel — the mean, the profile, the gusts and the turbulence's table of modes,
//! generated on the host from the seed (the kernel never draws a random number), so both
//! backends evaluate the same sum of the same modes.

use bytemuck::{Pod, Zeroable};

use super::error::GpuError;
use super::layout::GpuReal;
use crate::model::{Model, TipMode};
use crate::output::TimeseriesRow;
use crate::wind::{ShearProfile, WindField, TURBULENCE_MODES};

/// Gusts per deployment the kernel takes.
pub const MAX_GUSTS: usize = 4;
/// Reals per mode in `WindCoeffs::modes`: k (3), ω, φ, amplitude (3).
pub const WIND_MODE_REALS: usize = 8;
/// Reals per gust in `WindCoeffs::gusts`: amplitude (3), ℓ, t_start, e1 (3).
pub const WIND_GUST_REALS: usize = 8;
/// `WindCoeffs::profile`
pub const WIND_PROFILE_NONE: u32 = 0;
pub const WIND_PROFILE_POWER: u32 = 1;
pub const WIND_PROFILE_LOG: u32 = 2;

/// WGSL `WindCoeffs`. `profile_param` is the power law's exponent or the log law's z0.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindCoeffs<R> {
    pub n_modes: u32,
    pub n_gusts: u32,
    pub profile: u32,
    pub pad: u32,
    pub mean: [R; 3],
    pub profile_param: R,
    pub reference_height_m: R,
    pub ground_height_m: R,
    pub station_spacing_m: R,
    /// U = |V|, the speed the gusts travel at.
    pub gust_speed: R,
    pub gusts: [R; WIND_GUST_REALS * MAX_GUSTS],
    pub modes: [R; WIND_MODE_REALS * TURBULENCE_MODES],
}

// SAFETY: repr(C), a 16-byte u32 header then reals R ∈ {f32, f64} (8 + 32 + 512, an even
// count): no padding, every bit pattern valid (the sizes are asserted below).
unsafe impl<R: GpuReal> Zeroable for WindCoeffs<R> {}
unsafe impl<R: GpuReal> Pod for WindCoeffs<R> {}

const _: () = {
    use std::mem::size_of;
    const REALS: usize = 8 + WIND_GUST_REALS * MAX_GUSTS + WIND_MODE_REALS * TURBULENCE_MODES;
    assert!(size_of::<WindCoeffs<f64>>() == 16 + 8 * REALS);
    assert!(size_of::<WindCoeffs<f32>>() == 16 + 4 * REALS);
};

/// Loop iterations of the kernel's shear profile at one point (wind.wgsl: the power law's
/// real_ln and real_exp, the log law's two real_ln: ≈ 10 halvings, 11 and 18 series terms, ≤ 12
/// squarings; math.wgsl), rounded up.
pub const PROFILE_LOOP_COST: u32 = 64;

impl WindCoeffs<f64> {
    /// Loop iterations of one `wind_velocity` (the gusts' loop, the turbulence's modes, the
    /// profile's series): what each link or node adds to an evaluation's loop budget on
    /// llvmpipe ([`super::simulate::LOOP_COST_PER_LINK`]).
    pub fn loop_cost(&self) -> u32 {
        let profile = if self.profile == WIND_PROFILE_NONE {
            0
        } else {
            PROFILE_LOOP_COST
        };
        self.n_modes + 4 * self.n_gusts + profile
    }

    /// The packed field (too many gusts: a layout error naming the limit).
    pub fn pack(field: &WindField) -> Result<Self, GpuError> {
        if field.gusts.len() > MAX_GUSTS {
            return Err(GpuError::Layout(format!(
                "the wind has {} gusts; the kernel takes at most {MAX_GUSTS}",
                field.gusts.len()
            )));
        }
        let mut c = WindCoeffs::<f64>::zeroed();
        c.mean = [field.mean.x, field.mean.y, field.mean.z];
        c.gust_speed = field.mean.norm();
        match field.profile {
            None => c.profile = WIND_PROFILE_NONE,
            Some(ShearProfile::Power {
                exponent,
                reference_height_m,
                ground_height_m,
            }) => {
                c.profile = WIND_PROFILE_POWER;
                c.profile_param = exponent;
                c.reference_height_m = reference_height_m;
                c.ground_height_m = ground_height_m;
            }
            Some(ShearProfile::Log {
                roughness_length_m,
                reference_height_m,
                ground_height_m,
            }) => {
                c.profile = WIND_PROFILE_LOG;
                c.profile_param = roughness_length_m;
                c.reference_height_m = reference_height_m;
                c.ground_height_m = ground_height_m;
            }
        }
        c.n_gusts = field.gusts.len() as u32;
        for (i, g) in field.gusts.iter().enumerate() {
            let r = &mut c.gusts[WIND_GUST_REALS * i..WIND_GUST_REALS * (i + 1)];
            r[..3].copy_from_slice(g.amplitude.as_slice());
            r[3] = g.length_m;
            r[4] = g.start_s;
            r[5..8].copy_from_slice(g.direction.as_slice());
        }
        if let Some(turb) = &field.turbulence {
            c.n_modes = turb.modes.len() as u32;
            c.station_spacing_m = turb.station_spacing_m;
            for (i, m) in turb.modes.iter().enumerate() {
                let r = &mut c.modes[WIND_MODE_REALS * i..WIND_MODE_REALS * (i + 1)];
                r[..3].copy_from_slice(m.k.as_slice());
                r[3] = m.omega;
                r[4] = m.phase;
                r[5..8].copy_from_slice(m.amplitude.as_slice());
            }
        }
        Ok(c)
    }

    pub fn cast<S: GpuReal>(&self) -> WindCoeffs<S> {
        let c = |x: f64| S::from_f64(x);
        WindCoeffs {
            n_modes: self.n_modes,
            n_gusts: self.n_gusts,
            profile: self.profile,
            pad: self.pad,
            mean: self.mean.map(c),
            profile_param: c(self.profile_param),
            reference_height_m: c(self.reference_height_m),
            ground_height_m: c(self.ground_height_m),
            station_spacing_m: c(self.station_spacing_m),
            gust_speed: c(self.gust_speed),
            gusts: self.gusts.map(c),
            modes: self.modes.map(c),
        }
    }
}

/// The wind pool (group 1, binding 7): entry 0 is a zeroed field (the deployments whose wind
/// is constant name it and never read it); a deployment with a field names its own entry.
#[derive(Debug, Clone)]
pub struct WindPool {
    pub fields: Vec<WindCoeffs<f64>>,
}

impl Default for WindPool {
    fn default() -> Self {
        WindPool {
            fields: vec![WindCoeffs::zeroed()],
        }
    }
}

impl WindPool {
    /// The `DeploymentCoeffs::wind_field` of a deployment: 0 for a constant wind (the kernel
    /// takes the old path on `DeploymentCoeffs::wind`), else its entry.
    pub fn push(&mut self, field: &WindField) -> Result<u32, GpuError> {
        if field.is_constant() {
            return Ok(0);
        }
        self.fields.push(WindCoeffs::pack(field)?);
        Ok((self.fields.len() - 1) as u32)
    }

    pub fn to_bytes(&self, precision: super::layout::Precision) -> Vec<u8> {
        use super::layout::Precision;
        match precision {
            Precision::F64 => bytemuck::cast_slice(&self.fields).to_vec(),
            Precision::F32 => {
                let v: Vec<WindCoeffs<f32>> = self.fields.iter().map(|f| f.cast()).collect();
                bytemuck::cast_slice(&v).to_vec()
            }
        }
    }
}

/// Fills the wind columns of timeseries.csv (`TimeseriesRow::wind_seen_mps`) of a run whose
/// series the kernel recorded (scalars only, no cable points), on the host with the CPU
/// recorder's function of position and time (`WindField::velocity`): at Ĉ, whose position is
/// `platform_c.path` at t, and at the tip where it is prescribed (`tip.condition` fixed or a
/// path). The tip sliding on TP or free and the mid-cable point are positions of the state,
/// which the series does not hold: NaN there. A constant wind writes no columns (None), as on
/// the CPU.
pub fn wind_seen_of_series(model: &Model, rows: &mut [TimeseriesRow]) {
    let field = &model.wind_field;
    if field.is_constant() {
        return;
    }
    let nan = crate::trajectory::Vec3::repeat(f64::NAN);
    for r in rows {
        let t = r.t_s;
        let c = model.c_path.eval(t).pos;
        let tip = match &model.tip {
            TipMode::Fixed(p) => Some(*p),
            TipMode::Path(path) => Some(path.eval(t).pos),
            TipMode::Track | TipMode::Free => None,
        };
        let at = |x: Option<crate::trajectory::Vec3>| x.map_or(nan, |x| field.velocity(&x, t));
        let (wc, wm, wt) = (at(Some(c)), nan, at(tip));
        r.wind_seen_mps = Some([wc.x, wc.y, wc.z, wm.x, wm.y, wm.z, wt.x, wt.y, wt.z]);
    }
}
