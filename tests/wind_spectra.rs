//! The turbulence against the von Kármán spectra of issue 18, computed independently of the
//! generator: one-point time series from the public field (`WindField::velocity`), Welch's
//! method (Hann window, 50 % overlap, a radix-2 FFT written here), averaged over
//! realisations (seeds), against S_u and S_v of the issue; the variance per component; and
//! the mapping of σ onto the wind frame for a mean wind that is not along n1.

use cablesweep::scenario::Wind;
use cablesweep::trajectory::Vec3;
use cablesweep::wind::WindField;
use std::f64::consts::PI;

/// In-place radix-2 FFT (Cooley–Tukey), re/im of length 2^m.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * PI / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let tr = re[b] * c - im[b] * s;
                let ti = re[b] * s + im[b] * c;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

/// One-sided PSD by Welch (segments of `nseg`, Hann, 50 % overlap, each segment's mean
/// removed), bins j = 0..nseg/2 at f = j/(nseg dt).
fn welch(x: &[f64], dt: f64, nseg: usize) -> Vec<f64> {
    let w: Vec<f64> = (0..nseg)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / nseg as f64).cos())
        .collect();
    let w2: f64 = w.iter().map(|a| a * a).sum();
    let mut psd = vec![0.0; nseg / 2 + 1];
    let mut count = 0;
    let mut start = 0;
    while start + nseg <= x.len() {
        let seg = &x[start..start + nseg];
        let mean = seg.iter().sum::<f64>() / nseg as f64;
        let mut re: Vec<f64> = seg.iter().zip(&w).map(|(a, b)| (a - mean) * b).collect();
        let mut im = vec![0.0; nseg];
        fft(&mut re, &mut im);
        for j in 0..=nseg / 2 {
            let p = (re[j] * re[j] + im[j] * im[j]) * dt / w2;
            psd[j] += if j == 0 || j == nseg / 2 { p } else { 2.0 * p };
        }
        count += 1;
        start += nseg / 2;
    }
    psd.iter().map(|p| p / count as f64).collect()
}

/// The von Kármán forms: S_u with L, S_v (and S_w) with L_v = L/2.
fn s_u(f: f64, sigma: f64, l: f64, u: f64) -> f64 {
    let n = f * l / u;
    4.0 * sigma * sigma * (l / u) / (1.0 + 70.8 * n * n).powf(5.0 / 6.0)
}
fn s_v(f: f64, sigma: f64, l: f64, u: f64) -> f64 {
    let lv = 0.5 * l;
    let n = f * lv / u;
    4.0 * sigma * sigma * (lv / u) * (1.0 + 755.2 * n * n) / (1.0 + 283.2 * n * n).powf(11.0 / 6.0)
}

fn wind(azimuth_deg: f64, sigma: [f64; 3], l: f64, seed: u64) -> Wind {
    toml::from_str(&format!(
        "speed_mps = 10.0\nazimuth_deg = {azimuth_deg}\nelevation_deg = 0.0\n\
         turbulence = {{ model = \"von_karman\", sigma_mps = {sigma:?}, length_scale_m = {l}, seed = {seed} }}\n"
    ))
    .unwrap()
}

/// The wind frame as docs/scenario.md defines it, computed here: e1 along the (horizontal)
/// mean wind, e2 = n2, e3 = e1 × e2.
fn frame(azimuth_deg: f64) -> [Vec3; 3] {
    let a = azimuth_deg.to_radians();
    let e1 = Vec3::new(a.cos(), 0.0, a.sin());
    let e2 = Vec3::new(0.0, 1.0, 0.0);
    [e1, e2, e1.cross(&e2)]
}

#[test]
#[allow(clippy::needless_range_loop)] // three component series filled in step
fn one_point_spectra_and_variances_are_von_karman() {
    // U = 10 m/s, L = 10 m: L/U = 1 s, so fL/U = 0.1–10 is 0.1–10 Hz. dt = 0.01 s puts the
    // Nyquist frequency at 50 Hz, where S_u is 2 % of its value at 10 Hz (little aliasing);
    // segments of 4096 samples (41 s) resolve 0.024 Hz, five bins in the lowest band.
    let (speed, l, dt, nseg) = (10.0, 10.0, 0.01, 4096);
    let sigma = [2.0, 1.2, 1.6];
    let azimuth = 30.0;
    let e = frame(azimuth);
    let realisations = 96;
    let n = 4 * nseg; // seven half-overlapping segments
    let x0 = Vec3::new(3.0, 20.0, -7.0);
    let mut psd = [
        vec![0.0; nseg / 2 + 1],
        vec![0.0; nseg / 2 + 1],
        vec![0.0; nseg / 2 + 1],
    ];
    let mut var = [0.0; 3];
    for seed in 0..realisations {
        let field = WindField::new(&wind(azimuth, sigma, l, 1000 + seed));
        let mean = field.mean;
        let mut series = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for i in 0..n {
            let v = field.velocity(&x0, i as f64 * dt) - mean;
            for c in 0..3 {
                series[c][i] = v.dot(&e[c]);
            }
        }
        for c in 0..3 {
            let m = series[c].iter().sum::<f64>() / n as f64;
            var[c] += series[c].iter().map(|a| (a - m) * (a - m)).sum::<f64>() / n as f64;
            for (acc, p) in psd[c].iter_mut().zip(welch(&series[c], dt, nseg)) {
                *acc += p;
            }
        }
    }
    for c in 0..3 {
        var[c] /= realisations as f64;
        // 10 %: the bound. One realisation's variance scatters by about ±25 % (the
        // energy sits in a dozen modes); over 96 the mean's scatter is about 3 %, so 10 % is
        // three standard deviations; a 41 s × 4 record also sees all but the slowest modes.
        let rel = var[c] / (sigma[c] * sigma[c]) - 1.0;
        assert!(
            rel.abs() < 0.10,
            "component {c}: variance {} vs σ² {}",
            var[c],
            sigma[c] * sigma[c]
        );
        for p in psd[c].iter_mut() {
            *p /= realisations as f64;
        }
    }
    // bands a third of a decade wide from fL/U = 0.1 to 10: the average of the estimate over
    // the bins in a band against the average of the von Kármán form over the same bins
    let df = 1.0 / (nseg as f64 * dt);
    for b in 0..6 {
        let (lo, hi) = (
            0.1 * 10f64.powf(b as f64 / 3.0),
            0.1 * 10f64.powf((b + 1) as f64 / 3.0),
        );
        let (flo, fhi) = (lo * speed / l, hi * speed / l);
        let bins: Vec<usize> = (1..=nseg / 2)
            .filter(|&j| j as f64 * df >= flo && (j as f64 * df) < fhi)
            .collect();
        assert!(bins.len() >= 4, "band {b}: {} bins", bins.len());
        for c in 0..3 {
            let got: f64 = bins.iter().map(|&j| psd[c][j]).sum::<f64>() / bins.len() as f64;
            let want: f64 = bins
                .iter()
                .map(|&j| {
                    let f = j as f64 * df;
                    if c == 0 {
                        s_u(f, sigma[0], l, speed)
                    } else {
                        s_v(f, sigma[c], l, speed)
                    }
                })
                .sum::<f64>()
                / bins.len() as f64;
            // 20 %: the bound. The estimate's scatter per band is a few per cent over
            // 96 realisations × 7 segments; the generator's truncation at k L_e = 1000 keeps
            // 97 % of S_u at fL/U = 10; the Hann window's leakage on these smooth spectra is
            // below 1 %.
            let rel = got / want - 1.0;
            assert!(
                rel.abs() < 0.20,
                "component {c}, fL/U in [{lo:.3}, {hi:.3}): PSD {got:.4e} vs von Kármán {want:.4e} ({:+.1} %)",
                100.0 * rel
            );
        }
    }
}

#[test]
fn each_seed_is_its_own_realisation_and_the_same_seed_the_same() {
    let a = WindField::new(&wind(0.0, [1.0, 1.0, 1.0], 50.0, 1));
    let b = WindField::new(&wind(0.0, [1.0, 1.0, 1.0], 50.0, 1));
    let c = WindField::new(&wind(0.0, [1.0, 1.0, 1.0], 50.0, 2));
    let x = Vec3::new(1.0, 2.0, 3.0);
    assert_eq!(a.velocity(&x, 0.7), b.velocity(&x, 0.7));
    assert_ne!(a.velocity(&x, 0.7), c.velocity(&x, 0.7));
}
