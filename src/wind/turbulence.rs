//! Frozen homogeneous turbulence as a sum of random Fourier modes drawn from the isotropic von
//! Kármán energy spectrum (Kraichnan's method), advected with the mean wind (Taylor).
//!
//! ## The method
//! u′(x, t) = Σₙ aₙ cos(kₙ·(x − V t) + φₙ), each mode a plane wave of wavevector kₙ whose
//! amplitude vector aₙ is normal to kₙ (the field is divergence-free before the σ scaling).
//! Mode n has |kₙ| drawn log-uniformly in the n-th of [`TURBULENCE_MODES`] equal shells of
//! ln k between k_min and k_max, a direction uniform on the sphere, aₙ's direction uniform
//! in the plane normal to kₙ and φₙ uniform: with |aₙ|² = 4 E(k) k ln(k_hi/k_lo), the field's
//! expected energy spectrum is E(k) on [k_min, k_max], so the expected one-point spectra in
//! time at mean speed U are the von Kármán forms of the issue — for the along-wind component
//! (length L) and the two others (L/2, isotropy) — and the variance per component is
//! exactly σ² after the truncation's small deficit (1.5 %) is put back (`variance_kept`).
//! Every realisation comes from the seed alone (ChaCha20): no grid is stored, so any point at
//! any time is evaluated on either backend from the same table of modes.
//!
//! E(k) = 1.4528 σ² L_e (k L_e)⁴ / (1 + (k L_e)²)^{17/6}, L_e = L √70.8 / (2π) = 1.339 L
//! (the k₁ of S_u(f) is 2πf/U: 70.8 (fL/U)² = (k₁L_e)²); 1.4528 makes ∫E = 3σ²/2.
//!
//! ## The choices
//! - **Number of modes: 64** (16 shells per decade over 4 decades). The expected spectra
//!   are exact for any number; 64 keeps one realisation's one-point variance within about
//!   ±25 % of σ² (the energy sits in the dozen shells around k L_e ≈ 1) while costing 64
//!   cosines per evaluated point.
//! - **The lowest wavenumber k_min = 0.05/L_e**: E ∝ k⁴ below the peak, so the energy left
//!   out below it is 3·10⁻⁷ of σ², and fL/U = 0.1 (k₁L_e = 0.84) is well above it.
//! - **The highest k_max = 1000/L_e**: the one-point spectrum at k₁ collects every |k| ≥ k₁,
//!   so the truncation must sit well above the highest frequency of interest: at fL/U = 10
//!   (k₁L_e = 84) the kept part is 97 % (u) and 99 % (v, w) of the von Kármán value, and the
//!   variance kept is 98.5 % (restored by scaling, see above).
//! - **Cost per evaluation**: per point, 64 × (a dot product, one cosine, three
//!   multiply-adds); the cosines are branch-free polynomials ([`cos_packed`]) so the mode loop
//!   packs (≈ 0.5 µs per point on one core). On the cable the turbulence is evaluated only at
//!   stations `station_spacing_m` apart in arc length (default L/2, see [`super::stations`])
//!   and interpolated linearly between them, as the issue suggests: the field's energy lies
//!   at scales L/2 and up (the energy-containing eddies, k L_e ≈ 1, are ≈ 8 L long, sixteen
//!   stations a wavelength), far longer than a link, so a cable of a few hundred 1–4 m links
//!   costs a handful of station evaluations (the paper example: 1.5× the constant wind's
//!   time, docs/performance.md "Turbulent wind"). Scales shorter than two stations (λ < L,
//!   ≈ 1.45 (2π L_e/L)^{−2/3} ≈ 35 % of σ²) are felt exactly at the stations and linearly
//!   between them; `station_spacing_m` refines this at its cost (L/4: 1.55×, L/8: 1.9×).

// fdlibm's constants as published (more digits than an f64 holds)
#![allow(clippy::excessive_precision)]

use crate::trajectory::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// Modes per realisation (the WGSL's mode table has as many rows).
pub const TURBULENCE_MODES: usize = 64;
/// k_min L_e and k_max L_e.
pub const K_MIN_LE: f64 = 0.05;
pub const K_MAX_LE: f64 = 1000.0;
/// L_e / L: √70.8 / (2π), from S_u's denominator.
pub const VON_KARMAN_LE_PER_L: f64 = 1.339_173_233_928_075;
/// 1.4528: the von Kármán energy spectrum's constant (∫₀^∞ E dk = 3σ²/2).
pub const VON_KARMAN_E_CONST: f64 = 1.452_762_112_210_973_3;

/// The isotropic von Kármán energy spectrum of unit σ at wavenumber k (rad/m), L_e given.
pub fn von_karman_energy(k: f64, le: f64) -> f64 {
    let x = k * le;
    VON_KARMAN_E_CONST * le * x.powi(4) / (1.0 + x * x).powf(17.0 / 6.0)
}

/// The fraction of σ² the modes' range [k_min, k_max] holds (log-trapezoid quadrature of
/// E, independent of L).
pub fn variance_kept() -> f64 {
    let n = 4000;
    let (a, b) = (K_MIN_LE.ln(), K_MAX_LE.ln());
    let h = (b - a) / n as f64;
    let mut s = 0.0;
    for i in 0..=n {
        let x = (a + h * i as f64).exp();
        let w = if i == 0 || i == n { 0.5 } else { 1.0 };
        s += w * von_karman_energy(x, 1.0) * x;
    }
    s * h / 1.5
}

/// One plane wave: u′ += amplitude · cos(k·x − ω t + phase), ω = k·V (Taylor), all in the
/// n-frame and with σ applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    pub k: Vec3,
    pub omega: f64,
    pub phase: f64,
    pub amplitude: Vec3,
}

/// The scenario's turbulence, compiled: its modes (and the same as arrays, for the packed
/// evaluation).
#[derive(Debug, Clone, PartialEq)]
pub struct Turbulence {
    pub modes: Vec<Mode>,
    /// k_x, k_y, k_z, ω, φ, a_x, a_y, a_z of every mode, mode-major per component.
    packed: [[f64; TURBULENCE_MODES]; 8],
    /// L, the along-wind integral length scale (m).
    pub length_scale_m: f64,
    /// Where the cable samples it (m of arc length between stations).
    pub station_spacing_m: f64,
}

/// A unit vector uniform on the sphere, and two unit vectors completing it to an orthonormal
/// basis.
fn random_direction(rng: &mut ChaCha20Rng) -> (Vec3, Vec3, Vec3) {
    let c = 2.0 * rng.gen::<f64>() - 1.0;
    let s = (1.0 - c * c).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * rng.gen::<f64>();
    let khat = Vec3::new(s * phi.cos(), s * phi.sin(), c);
    let helper = if khat.x.abs() < 0.9 {
        Vec3::new(1.0, 0.0, 0.0)
    } else {
        Vec3::new(0.0, 1.0, 0.0)
    };
    let a = khat.cross(&helper).normalize();
    let b = khat.cross(&a);
    (khat, a, b)
}

impl Turbulence {
    /// The realisation of `seed`: unit-σ isotropic modes in the wind frame (e1, e2, e3), then
    /// component i scaled by σᵢ and rotated into the n-frame; ω from the advecting mean wind.
    pub fn new(
        sigma: [f64; 3],
        length_scale_m: f64,
        seed: u64,
        frame: &super::WindFrame,
        advection: Vec3,
        station_spacing_m: f64,
    ) -> Turbulence {
        let le = VON_KARMAN_LE_PER_L * length_scale_m;
        let (k_min, k_max) = (K_MIN_LE / le, K_MAX_LE / le);
        let shell = (k_max / k_min).ln() / TURBULENCE_MODES as f64;
        let restore = 1.0 / variance_kept();
        let mut rng = ChaCha20Rng::seed_from_u64(seed);
        let modes = (0..TURBULENCE_MODES)
            .map(|n| {
                let k_lo = k_min * (shell * n as f64).exp();
                let k = k_lo * (shell * rng.gen::<f64>()).exp();
                let (khat, a, b) = random_direction(&mut rng);
                let psi = std::f64::consts::TAU * rng.gen::<f64>();
                let phase = std::f64::consts::TAU * rng.gen::<f64>();
                let size = (4.0 * von_karman_energy(k, le) * k * shell * restore).sqrt();
                let dir = a * psi.cos() + b * psi.sin();
                // wind-frame components (unit σ) → σᵢ scaling → n-frame
                let amp = [sigma[0] * dir.x, sigma[1] * dir.y, sigma[2] * dir.z];
                let kv = frame.to_n([khat.x * k, khat.y * k, khat.z * k]);
                Mode {
                    k: kv,
                    omega: kv.dot(&advection),
                    phase,
                    amplitude: frame.to_n(amp) * size,
                }
            })
            .collect::<Vec<Mode>>();
        let mut packed = [[0.0; TURBULENCE_MODES]; 8];
        for (i, m) in modes.iter().enumerate() {
            let row = [
                m.k.x,
                m.k.y,
                m.k.z,
                m.omega,
                m.phase,
                m.amplitude.x,
                m.amplitude.y,
                m.amplitude.z,
            ];
            for (c, v) in row.into_iter().enumerate() {
                packed[c][i] = v;
            }
        }
        Turbulence {
            modes,
            packed,
            length_scale_m,
            station_spacing_m,
        }
    }

    /// u′ at point `x` and time `t` (n-frame): Σ a cos(k·x − ω t + φ), the cosines in one
    /// packed pass ([`cos_packed`]), then summed mode by mode (the kernel's order).
    #[inline(always)]
    pub fn velocity(&self, x: &Vec3, t: f64) -> Vec3 {
        let [kx, ky, kz, omega, phase, ax, ay, az] = &self.packed;
        let mut c = [0.0; TURBULENCE_MODES];
        for m in 0..TURBULENCE_MODES {
            c[m] = cos_packed(kx[m] * x.x + ky[m] * x.y + kz[m] * x.z - omega[m] * t + phase[m]);
        }
        let mut u = Vec3::zeros();
        for m in 0..TURBULENCE_MODES {
            u += Vec3::new(ax[m], ay[m], az[m]) * c[m];
        }
        u
    }
}

/// 1.5·2⁵²: adding and subtracting it rounds an f64 below 2⁵¹ to the nearest integer.
const ROUND: f64 = 6_755_399_441_055_744.0;
// π/2 in three 33-bit parts (fdlibm's pio2_1, pio2_2, pio2_3): k·part is exact for |k| < 2²⁰
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
const PIO2_2: f64 = 6.077_100_506_303_965_976_6e-11;
const PIO2_3: f64 = 2.022_266_248_711_166_455_8e-21;
// fdlibm's __kernel_sin and __kernel_cos coefficients on [−π/4, π/4]
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-1,
    8.333_333_333_322_489_461_24e-3,
    -1.984_126_982_985_794_931_34e-4,
    2.755_731_370_707_006_767_89e-6,
    -2.505_076_025_340_686_341_95e-8,
    1.589_690_995_211_550_102_21e-10,
];
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-2,
    -1.388_888_888_887_410_957_49e-3,
    2.480_158_728_947_672_941_78e-5,
    -2.755_731_435_139_066_330_35e-7,
    2.087_572_321_298_174_827_90e-9,
    -1.135_964_755_778_819_482_65e-11,
];

/// cos x for |x| < 2²⁰·π/2 without branches or library calls, so a loop of them packs:
/// x = k·π/2 + r (Cody–Waite, three parts), fdlibm's polynomials on r, the quadrant by
/// arithmetic on q = k − 4·round(k/4) ∈ {−2, …, 2}. Within a few ulp of `f64::cos` (the
/// kernel's `real_cos` is the same method: tests/gpu_wind.rs).
#[inline(always)]
pub fn cos_packed(x: f64) -> f64 {
    let k = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let sin_r = r + r * z * (S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])))));
    let cos_r = 1.0 - 0.5 * z
        + z * z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
    let q = k - 4.0 * ((0.25 * k + ROUND) - ROUND);
    let q2 = q * q;
    // q = 0: cos r; ±2: −cos r; 1: −sin r; −1 (≡ 3): sin r
    let odd = q2 * (4.0 - q2) / 3.0;
    odd * (-q * sin_r) + (1.0 - odd) * (1.0 - 0.5 * q2) * cos_r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cos_packed_is_cos() {
        // across quadrants, signs and the phases the modes see (|arg| up to 1e5 rad); 4e-16:
        // a few ulp of |cos| ≤ 1 (the reduction's residue and the polynomials')
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = (i as f64 - 100_000.0) * 0.7310585786300049;
            worst = worst.max((cos_packed(x) - x.cos()).abs());
        }
        assert!(worst < 4e-16, "worst {worst:e}");
        for x in [0.0, 1e-300, -1e-9, std::f64::consts::FRAC_PI_4, 1e5] {
            assert!((cos_packed(x) - x.cos()).abs() < 4e-16, "{x}");
        }
    }
}
