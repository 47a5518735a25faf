//! The bracket of an event's root in the Illinois iterations of event location.

/// The fraction of the event tolerance a trial keeps inside the bracket (`Bracket::trial`).
/// The located time (the bracket's right end) then lies at most this far past the root in
/// the usual end, a secant on the root: small, because a located split overshoots by
/// L̇·that, which the payout counts (60 splits at L̇ ≤ 100 m/s: ≤ 6e−8 m, against the
/// micrometre `SPLIT_SLACK_M` allows when the last split coincides with the emptying; at tol/2
/// the paper example's 60th split was lost).
pub const LOCATE_MARGIN: f64 = 0.01;

/// The bracket of an event's root in Illinois iterations: g(ta) < 0 ≤ g(tb).
#[derive(Debug, Clone, Copy)]
pub(super) struct Bracket {
    pub ta: f64,
    pub ga: f64,
    pub tb: f64,
    pub gb: f64,
    /// +1 / −1: the last trial replaced tb / ta (0 before the first).
    side: i8,
}

impl Bracket {
    pub fn new(ta: f64, ga: f64, tb: f64, gb: f64) -> Self {
        Bracket {
            ta,
            ga,
            tb,
            gb,
            side: 0,
        }
    }

    /// The next trial time (while tb − ta > tol): the secant root (bisection when it is not
    /// in the bracket, NaN included, or after 40 iterations), kept `LOCATE_MARGIN`·tol inside
    /// both ends. Without that margin a secant that hits the root to rounding (g(tb) = 0, e.g.
    /// T_C exactly T̄) leaves every later secant on tb, and the bracket shrinks by bisection
    /// alone: 12 iterations where 6 do, a count that follows the last bit of g (the cause of
    /// gpu_simulate's rhs_evals mismatch, issue 10). With it the trial just past the root
    /// closes the bracket at once. Where the margin is below the rounding of t (f32), the
    /// clamped trial would sit on an end: bisection then, as before.
    pub fn trial(&self, iter: usize, tol: f64) -> f64 {
        let (ta, tb) = (self.ta, self.tb);
        let mut tc = tb - self.gb * (tb - ta) / (self.gb - self.ga);
        if !(tc >= ta && tc <= tb) || iter >= 40 {
            tc = 0.5 * (ta + tb);
        }
        let margin = LOCATE_MARGIN * tol;
        tc = tc.max(ta + margin).min(tb - margin);
        if !(tc > ta && tc < tb) {
            tc = 0.5 * (ta + tb);
        }
        tc
    }

    /// The bracket after g(tc) = gc (Illinois: the end kept twice has its g halved).
    pub fn update(&mut self, tc: f64, gc: f64) {
        if gc >= 0.0 {
            (self.tb, self.gb) = (tc, gc);
            if self.side == 1 {
                self.ga *= 0.5;
            }
            self.side = 1;
        } else {
            (self.ta, self.ga) = (tc, gc);
            if self.side == -1 {
                self.gb *= 0.5;
            }
            self.side = -1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Bracket, LOCATE_MARGIN};

    /// Illinois on g over (ta, tb] until the bracket is ≤ tol, as `Sim::locate_on_steps` runs it:
    /// (right end, iterations).
    fn illinois(g: impl Fn(f64) -> f64, ta: f64, tb: f64, tol: f64) -> (f64, usize) {
        let mut br = Bracket::new(ta, g(ta), tb, g(tb));
        let mut iters = 0;
        while br.tb - br.ta > tol && iters < 200 {
            let tc = br.trial(iters, tol);
            br.update(tc, g(tc));
            iters += 1;
        }
        assert!(br.tb - br.ta <= tol, "bracket [{}, {}]", br.ta, br.tb);
        (br.tb, iters)
    }

    /// A secant that lands on the root exactly (a linear g: the first secant is exact,
    /// g(tc) = 0) closes the bracket with one more trial. Without the margin (the old rule)
    /// every later secant fell on tb and bisection took 29 iterations from a unit bracket to
    /// 1e−9.
    #[test]
    fn a_secant_on_the_root_closes_the_bracket_at_once() {
        let tol = 1e-9;
        let (t, iters) = illinois(|t| t - 0.25, 0.0, 1.0, tol);
        // the root is in the final bracket, whose right end is returned: within the margin
        // of it (the trial past a root on which a secant landed)
        assert!(t >= 0.25 && t - 0.25 <= LOCATE_MARGIN * tol, "t = {t}");
        assert!(iters <= 2, "{iters} iterations");
    }

    /// A root at rounding distance from the right end (g(tb) is a last-bit value) is found
    /// as fast: the trial a margin to the left of tb decides.
    #[test]
    fn a_root_at_the_bracket_end_takes_two_trials() {
        let tol = 1e-9;
        let root = 1.0 - 1e-16;
        let (t, iters) = illinois(|t| (t - root) * 3.0, 0.0, 1.0, tol);
        assert!(t >= root && t - root <= LOCATE_MARGIN * tol, "t = {t}");
        assert!(iters <= 3, "{iters} iterations");
    }

    /// A smooth nonlinear g still converges superlinearly (the margin only acts near the
    /// ends): the root of t³ + t − 1 on (0, 1], ≈ 0.6823278, within the tolerance.
    #[test]
    fn a_nonlinear_root_is_located_within_the_tolerance() {
        let tol = 1e-9;
        let root = 0.682_327_803_828_019_3; // real root of t³ + t − 1 (Cardano)
        let (t, iters) = illinois(|t| t * t * t + t - 1.0, 0.0, 1.0, tol);
        assert!(t >= root - 1e-15 && t - root <= tol, "t = {t}");
        assert!(iters <= 12, "{iters} iterations");
    }
}
