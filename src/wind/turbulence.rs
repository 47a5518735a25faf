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
//! - **Cost per evaluation**: per point, 64 × (one dot product, one cosine, three
//!   multiply-adds) ≈ 64 × 25 flops plus the cosines. On the cable the turbulence is evaluated
//!   only at stations spaced by `station_spacing_m` (default L/8, see [`super::stations`])
//!   and interpolated linearly in arc length between them: the energy of the field lies at
//!   scales L/2 and above, far longer than a link.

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

/// The scenario's turbulence, compiled: its modes.
#[derive(Debug, Clone, PartialEq)]
pub struct Turbulence {
    pub modes: Vec<Mode>,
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
            .collect();
        Turbulence {
            modes,
            length_scale_m,
            station_spacing_m,
        }
    }

    /// u′ at point `x` and time `t` (n-frame).
    pub fn velocity(&self, x: &Vec3, t: f64) -> Vec3 {
        let mut u = Vec3::zeros();
        for m in &self.modes {
            let arg = m.k.x * x.x + m.k.y * x.y + m.k.z * x.z - m.omega * t + m.phase;
            u += m.amplitude * arg.cos();
        }
        u
    }
}
