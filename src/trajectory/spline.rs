use super::Vec3;

/// A natural cubic spline through (knot[i], point[i]) in 3-D: second derivatives `m` from the
/// usual tridiagonal system; linear extrapolation outside the knots (C¹).
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    pub knot: Vec<f64>,
    pub point: Vec<Vec3>,
    /// second derivative at each knot
    pub m: Vec<Vec3>,
}

impl CubicSpline {
    pub fn new(knot: Vec<f64>, point: Vec<Vec3>) -> Self {
        let n = knot.len();
        assert!(n >= 2 && point.len() == n);
        let mut m = vec![Vec3::zeros(); n];
        if n > 2 {
            // Thomas algorithm on the interior knots (natural ends: m_0 = m_{n-1} = 0).
            let k = n - 2;
            let mut c_prime = vec![0.0; k];
            let mut d_prime = vec![Vec3::zeros(); k];
            for j in 0..k {
                let i = j + 1;
                let h0 = knot[i] - knot[i - 1];
                let h1 = knot[i + 1] - knot[i];
                let a = h0 / 6.0;
                let b = (h0 + h1) / 3.0;
                let c = h1 / 6.0;
                let d = (point[i + 1] - point[i]) / h1 - (point[i] - point[i - 1]) / h0;
                let (cp, dp) = if j == 0 {
                    (c / b, d / b)
                } else {
                    let denom = b - a * c_prime[j - 1];
                    (c / denom, (d - d_prime[j - 1] * a) / denom)
                };
                c_prime[j] = cp;
                d_prime[j] = dp;
            }
            for j in (0..k).rev() {
                let next = if j + 1 < k { m[j + 2] } else { Vec3::zeros() };
                m[j + 1] = d_prime[j] - next * c_prime[j];
            }
        }
        CubicSpline { knot, point, m }
    }

    pub fn first_knot(&self) -> f64 {
        self.knot[0]
    }
    pub fn last_knot(&self) -> f64 {
        *self.knot.last().unwrap()
    }

    /// Position, first and second derivative at parameter x.
    pub fn eval(&self, x: f64) -> (Vec3, Vec3, Vec3) {
        let n = self.knot.len();
        if x < self.knot[0] || x > self.knot[n - 1] {
            let end = if x < self.knot[0] { 0 } else { n - 1 };
            let (p, d, _) = self.eval(self.knot[end]);
            return (p + d * (x - self.knot[end]), d, Vec3::zeros());
        }
        let i = match self.knot.binary_search_by(|k| k.partial_cmp(&x).unwrap()) {
            Ok(i) => i.min(n - 2),
            Err(i) => i - 1,
        };
        let h = self.knot[i + 1] - self.knot[i];
        let a = (self.knot[i + 1] - x) / h;
        let b = (x - self.knot[i]) / h;
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let (p0, p1) = (self.point[i], self.point[i + 1]);
        let pos = p0 * a + p1 * b + (m0 * (a * a * a - a) + m1 * (b * b * b - b)) * (h * h / 6.0);
        let d1 = (p1 - p0) / h + (m1 * (3.0 * b * b - 1.0) - m0 * (3.0 * a * a - 1.0)) * (h / 6.0);
        let d2 = m0 * a + m1 * b;
        (pos, d1, d2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_reproduces_a_line() {
        let knot = vec![0.0, 1.0, 2.5, 4.0];
        let point: Vec<Vec3> = knot
            .iter()
            .map(|&x| Vec3::new(x, 2.0 * x - 1.0, -x))
            .collect();
        let s = CubicSpline::new(knot.clone(), point.clone());
        for (k, p) in knot.iter().zip(&point) {
            assert!((s.eval(*k).0 - p).norm() < 1e-13);
        }
        // a natural spline through collinear points is that line: derivative exact
        let (_, d1, d2) = s.eval(1.7);
        assert!((d1 - Vec3::new(1.0, 2.0, -1.0)).norm() < 1e-12);
        assert!(d2.norm() < 1e-12);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let knot = vec![0.0, 1.0, 2.0, 3.5, 5.0];
        let point = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 2.0, 0.5),
            Vec3::new(2.0, 1.0, -0.5),
            Vec3::new(3.0, 3.0, 1.0),
            Vec3::new(5.0, 0.0, 0.0),
        ];
        let s = CubicSpline::new(knot, point);
        let h = 1e-6;
        for &x in &[0.3, 1.4, 2.9, 4.2] {
            let (p0, d1, d2) = s.eval(x);
            let (pp, dp, _) = s.eval(x + h);
            let (pm, dm, _) = s.eval(x - h);
            // central differences are O(h²) ≈ 1e-12 accurate, rounding O(ε/h) ≈ 1e-10
            assert!(((pp - pm) / (2.0 * h) - d1).norm() < 1e-8);
            assert!(((dp - dm) / (2.0 * h) - d2).norm() < 1e-7);
            let _ = p0;
        }
    }
}
