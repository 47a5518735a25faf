use crate::scenario::PiecewiseLinear;

/// A piecewise-linear rate r(t) through breakpoints, constant outside them, with its exact
/// integral (piecewise quadratic). Used for ẋ of P̄ and α̇ of Ĉ's orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    pub t: Vec<f64>,
    pub value: Vec<f64>,
    /// integral of the rate from t = 0 to t[i]
    cumulative: Vec<f64>,
}

impl Profile {
    pub fn new(p: &PiecewiseLinear) -> Self {
        let mut prof = Profile {
            t: p.t_s.clone(),
            value: p.value.clone(),
            cumulative: vec![0.0; p.t_s.len()],
        };
        for i in 0..prof.t.len() {
            prof.cumulative[i] = prof.integral_direct(prof.t[i]);
        }
        prof
    }

    /// Rate at time t and its time derivative. At a breakpoint the derivative is the
    /// right-hand one, the first breakpoint included (the run starts there: a slope 0 at
    /// t = 0 would give the first step a right-hand side its stages do not share).
    pub fn rate(&self, t: f64) -> (f64, f64) {
        let n = self.t.len();
        if t < self.t[0] {
            return (self.value[0], 0.0);
        }
        if t >= self.t[n - 1] {
            return (self.value[n - 1], 0.0);
        }
        let i = self.segment(t);
        let slope = (self.value[i + 1] - self.value[i]) / (self.t[i + 1] - self.t[i]);
        (self.value[i] + slope * (t - self.t[i]), slope)
    }

    /// ∫_0^t rate (the cumulative table plus the partial piece; no allocation).
    pub fn integral(&self, t: f64) -> f64 {
        let n = self.t.len();
        if t < 0.0 || self.t[0] < 0.0 && t < self.t[0] {
            return self.integral_direct(t);
        }
        // the last breakpoint at or before t (the first piece is constant from 0 to t[0])
        if t <= self.t[0] {
            return self.value[0] * t;
        }
        let i = if t >= self.t[n - 1] {
            n - 1
        } else {
            self.segment(t)
        };
        let (r, _) = self.rate(t);
        self.cumulative[i] + 0.5 * (self.value[i] + r) * (t - self.t[i])
    }

    fn integral_direct(&self, t: f64) -> f64 {
        // Sum exact trapezoids over the pieces between 0 and t (signed when t < 0).
        let (lo, hi, sign) = if t >= 0.0 {
            (0.0, t, 1.0)
        } else {
            (t, 0.0, -1.0)
        };
        let mut knots = vec![lo];
        knots.extend(self.t.iter().copied().filter(|&k| k > lo && k < hi));
        knots.push(hi);
        let mut acc = 0.0;
        for w in knots.windows(2) {
            let (a, b) = (w[0], w[1]);
            // the rate is linear on [a, b]: exact by the midpoint rule
            acc += (b - a) * self.rate(0.5 * (a + b)).0;
        }
        sign * acc
    }

    fn segment(&self, t: f64) -> usize {
        // index i with t[i] <= t < t[i+1]
        match self.t.binary_search_by(|k| k.partial_cmp(&t).unwrap()) {
            Ok(i) => i.min(self.t.len() - 2),
            Err(i) => i - 1,
        }
    }

    /// Breakpoints strictly inside (0, t_end): the integrator stops on them.
    pub fn breakpoints(&self, t_end: f64) -> impl Iterator<Item = f64> + '_ {
        self.t
            .iter()
            .copied()
            .filter(move |&k| k > 0.0 && k < t_end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_release_profile_integral() {
        // ẋ = 100 t for t < 1, 100 after: x(t) = 50 t² then 50 + 100 (t − 1).
        let p = Profile::new(&PiecewiseLinear {
            t_s: vec![0.0, 1.0],
            value: vec![0.0, 100.0],
        });
        assert!((p.integral(0.5) - 12.5).abs() < 1e-12);
        assert!((p.integral(3.0) - 250.0).abs() < 1e-12);
        assert_eq!(p.rate(0.25), (25.0, 100.0));
        assert_eq!(p.rate(2.0), (100.0, 0.0));
    }

    #[test]
    fn breakpoints_take_the_right_hand_slope() {
        let p = Profile::new(&PiecewiseLinear {
            t_s: vec![0.0, 2.0, 4.0],
            value: vec![0.0, 3.0, 1.0],
        });
        // exact: the slopes are ratios of small integers, the values are the breakpoints'
        assert_eq!(p.rate(0.0), (0.0, 1.5), "first breakpoint");
        assert_eq!(p.rate(2.0), (3.0, -1.0), "inner breakpoint");
        assert_eq!(
            p.rate(4.0),
            (1.0, 0.0),
            "last breakpoint: constant after it"
        );
        assert_eq!(p.rate(-1.0), (0.0, 0.0), "constant before the first");
        // a single breakpoint is a constant
        let c = Profile::new(&PiecewiseLinear {
            t_s: vec![0.0],
            value: vec![2.5],
        });
        assert_eq!(c.rate(0.0), (2.5, 0.0));
    }

    #[test]
    fn tabulated_integral_matches_piecewise_sum() {
        let p = Profile::new(&PiecewiseLinear {
            t_s: vec![-0.5, 0.3, 2.0, 4.0],
            value: vec![1.0, -2.0, 2.5, 0.0],
        });
        for k in 0..100 {
            let t = -1.0 + 0.061 * k as f64;
            // both are exact for piecewise-linear rates: agreement to rounding
            assert!(
                (p.integral(t) - p.integral_direct(t)).abs() < 1e-12,
                "t = {t}"
            );
        }
    }
}
