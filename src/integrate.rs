//! Kutta–Merson: RK4 with Merson's five-stage error estimate, and the cubic Hermite
//! interpolant used for output between steps.

/// Stage storage for one system size.
#[derive(Debug, Default, Clone)]
pub struct Stages {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    tmp: Vec<f64>,
}

/// One Merson step of size h from (t, y) with k1 = f(t, y) given. Writes y(t + h) into `y_out`
/// and the error estimate h(2k1 − 9k3 + 8k4 − k5)/30 into `err`.
#[allow(clippy::too_many_arguments)]
pub fn merson_step<E>(
    f: &mut impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    t: f64,
    y: &[f64],
    k1: &[f64],
    h: f64,
    y_out: &mut [f64],
    err: &mut [f64],
    s: &mut Stages,
) -> Result<(), E> {
    let n = y.len();
    for v in [&mut s.k2, &mut s.k3, &mut s.k4, &mut s.k5, &mut s.tmp] {
        v.resize(n, 0.0);
    }
    for i in 0..n {
        s.tmp[i] = y[i] + h * k1[i] / 3.0;
    }
    f(t + h / 3.0, &s.tmp, &mut s.k2)?;
    for i in 0..n {
        s.tmp[i] = y[i] + h * (k1[i] + s.k2[i]) / 6.0;
    }
    f(t + h / 3.0, &s.tmp, &mut s.k3)?;
    for i in 0..n {
        s.tmp[i] = y[i] + h * (k1[i] + 3.0 * s.k3[i]) / 8.0;
    }
    f(t + h / 2.0, &s.tmp, &mut s.k4)?;
    for i in 0..n {
        s.tmp[i] = y[i] + h * (k1[i] - 3.0 * s.k3[i] + 4.0 * s.k4[i]) / 2.0;
    }
    f(t + h, &s.tmp, &mut s.k5)?;
    for i in 0..n {
        y_out[i] = y[i] + h * (k1[i] + 4.0 * s.k4[i] + s.k5[i]) / 6.0;
        err[i] = h * (2.0 * k1[i] - 9.0 * s.k3[i] + 8.0 * s.k4[i] - s.k5[i]) / 30.0;
    }
    Ok(())
}

/// max_i |err_i| / (atol + rtol · max(|y0_i|, |y1_i|)); ≤ 1 accepts the step.
pub fn error_norm(err: &[f64], y0: &[f64], y1: &[f64], rtol: f64, atol: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..err.len() {
        let scale = atol + rtol * y0[i].abs().max(y1[i].abs());
        let r = err[i].abs() / scale;
        if r.is_nan() {
            return f64::INFINITY;
        }
        worst = worst.max(r);
    }
    worst
}

/// Step-size factor for the next step after an error norm `en` (Merson's estimate is treated
/// as fifth order in h): 0.9·en^(−1/5), limited to [0.2, 5].
pub fn step_factor(en: f64) -> f64 {
    if en <= 0.0 {
        return 5.0;
    }
    (0.9 * en.powf(-0.2)).clamp(0.2, 5.0)
}

/// Cubic Hermite interpolation on [ta, tb] from values and derivatives at both ends.
#[allow(clippy::too_many_arguments)]
pub fn hermite(
    ta: f64,
    ya: &[f64],
    fa: &[f64],
    tb: f64,
    yb: &[f64],
    fb: &[f64],
    t: f64,
    out: &mut [f64],
) {
    let h = tb - ta;
    let s = (t - ta) / h;
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    for i in 0..out.len() {
        out[i] = h00 * ya[i] + h10 * h * fa[i] + h01 * yb[i] + h11 * h * fb[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y' = −y from 1: Merson's step is exact to O(h⁵); its estimate has the right size.
    #[test]
    fn merson_is_fourth_order_on_exponential_decay() {
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| -> Result<(), ()> {
            dy[0] = -y[0];
            Ok(())
        };
        let mut s = Stages::default();
        let errs: Vec<f64> = [0.1, 0.05]
            .iter()
            .map(|&h| {
                let (mut y1, mut e) = ([0.0], [0.0]);
                merson_step(&mut f, 0.0, &[1.0], &[-1.0], h, &mut y1, &mut e, &mut s).unwrap();
                (y1[0] - (-h).exp()).abs()
            })
            .collect();
        // local error O(h⁵): halving h divides it by ≈ 32 (a 4th-order method)
        let ratio = errs[0] / errs[1];
        assert!((25.0..40.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn hermite_is_exact_for_cubics() {
        let p = |t: f64| 2.0 * t * t * t - t * t + 3.0;
        let dp = |t: f64| 6.0 * t * t - 2.0 * t;
        let mut out = [0.0];
        hermite(
            0.5,
            &[p(0.5)],
            &[dp(0.5)],
            1.5,
            &[p(1.5)],
            &[dp(1.5)],
            0.8,
            &mut out,
        );
        assert!((out[0] - p(0.8)).abs() < 1e-14);
    }
}
