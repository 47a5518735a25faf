//! Where the cable samples the turbulence: at stations every `spacing` m of arc length
//! (counted on the links' nominal lengths, which change only at events), linear in arc length
//! between them. The stations and weights depend on the discrete state alone, so the drag
//! stays a smooth function of (t, y) within a step — the adaptive integrator's error control
//! and event location see no freezing.

/// For links 0..n: `station[k]` is true where the turbulence is evaluated (link 0's end P_0,
/// the tip, and every link whose end is at least `spacing` of arc length past the previous
/// station); `weight[k]` ∈ [0, 1] places a link between the station before it (weight 0) and
/// the one after (weight 1), by nominal arc length.
use super::WindField;
use crate::trajectory::Vec3;

#[derive(Debug, Default, Clone, PartialEq)]
pub struct Stations {
    pub station: Vec<bool>,
    pub weight: Vec<f64>,
    /// The stations' link indices, in order (0 first, the tip last).
    pub index: Vec<usize>,
    /// The spacing and the nominal lengths of links 1.. the stations were placed for: placing
    /// again with the same is skipped (they change only at events, the evaluations between
    /// events, thousands of them, find the stations in place).
    placed_spacing: f64,
    placed_lengths: Vec<f64>,
}

impl Stations {
    /// Places the stations on links whose nominal lengths are `len(k)`, k in 0..n (link 0's
    /// own length is left out: it grows; its end P_0 is always a station).
    #[inline(always)]
    pub fn place(&mut self, n: usize, spacing: f64, len: impl Fn(usize) -> f64) {
        let same = self.station.len() == n
            && self.placed_spacing == spacing
            && self.placed_lengths.len() == n.saturating_sub(1)
            && self
                .placed_lengths
                .iter()
                .enumerate()
                .all(|(i, l)| *l == len(i + 1));
        if same {
            return;
        }
        self.placed_spacing = spacing;
        self.placed_lengths.clear();
        self.placed_lengths.extend((1..n).map(&len));
        self.station.clear();
        self.weight.clear();
        self.index.clear();
        self.station.resize(n, false);
        self.weight.resize(n, 0.0);
        if n == 0 {
            return;
        }
        self.station[0] = true;
        self.index.push(0);
        // `weight` holds each end's arc length after P_0 until its span is known
        let (mut s, mut last_s, mut last) = (0.0, 0.0, 0);
        for k in 1..n {
            s += self.placed_lengths[k - 1];
            self.weight[k] = s;
            if s - last_s >= spacing || k == n - 1 {
                self.station[k] = true;
                self.index.push(k);
                let span = s - last_s;
                for j in last + 1..k {
                    self.weight[j] = (self.weight[j] - last_s) / span;
                }
                self.weight[k] = 0.0;
                (last, last_s) = (k, s);
            }
        }
    }

    /// The wind at each link's end `pos[k]` at time t: the mean and the gusts there, plus the
    /// turbulence evaluated at the stations and interpolated between them (the stations
    /// placed for `pos.len()` links).
    #[inline(always)]
    pub fn sample(&self, field: &WindField, pos: &[Vec3], t: f64, out: &mut Vec<Vec3>) {
        let n = pos.len();
        out.clear();
        out.resize(n, Vec3::zeros());
        if let (Some(turb), Some((&first, rest))) = (&field.turbulence, self.index.split_first()) {
            // turbulence first (at the stations, then linear between them)
            let mut a = turb.velocity(&pos[first], t);
            out[first] = a;
            let mut last = first;
            for &k in rest {
                let b = turb.velocity(&pos[k], t);
                out[k] = b;
                let d = b - a;
                for (o, w) in out[last + 1..k].iter_mut().zip(&self.weight[last + 1..k]) {
                    *o = a + d * *w;
                }
                (a, last) = (b, k);
            }
        }
        if field.profile.is_none() && field.gusts.is_empty() {
            // the mean alone: mean_at + gusts_at is mean + 0 at every point
            let m = field.mean + Vec3::zeros();
            for o in out.iter_mut() {
                *o = m + *o;
            }
        } else {
            for (o, x) in out.iter_mut().zip(pos) {
                *o = field.mean_at(x) + field.gusts_at(x, t) + *o;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stations_every_spacing_and_at_both_ends() {
        let mut st = Stations::default();
        st.place(8, 2.5, |_| 1.0);
        // ends at s = 0, 1, …, 7: stations at 0, 3 (s = 3 ≥ 2.5), 6, and 7 (the tip)
        assert_eq!(
            st.station,
            vec![true, false, false, true, false, false, true, true]
        );
        // weights by arc length between the stations (exact thirds of a 3 m span)
        assert_eq!(st.weight[1], 1.0 / 3.0);
        assert_eq!(st.weight[5], (5.0 - 3.0) / 3.0);
        assert_eq!(st.weight[3], 0.0);
    }
}
