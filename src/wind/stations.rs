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
}

impl Stations {
    /// Places the stations on links whose nominal lengths are `len(k)`, k in 0..n (link 0's
    /// own length is left out: it grows; its end P_0 is always a station).
    #[inline(always)]
    pub fn place(&mut self, n: usize, spacing: f64, len: impl Fn(usize) -> f64) {
        self.station.clear();
        self.weight.clear();
        self.station.resize(n, false);
        self.weight.resize(n, 0.0);
        if n == 0 {
            return;
        }
        self.station[0] = true;
        // `weight` holds each end's arc length after P_0 until its span is known
        let (mut s, mut last_s, mut last) = (0.0, 0.0, 0);
        for k in 1..n {
            s += len(k);
            self.weight[k] = s;
            if s - last_s >= spacing || k == n - 1 {
                self.station[k] = true;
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
    /// turbulence evaluated at the stations and interpolated between them.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub fn sample(&self, field: &WindField, pos: &[Vec3], t: f64, out: &mut Vec<Vec3>) {
        let n = pos.len();
        out.clear();
        out.resize(n, Vec3::zeros());
        if field.turbulence.is_some() {
            // turbulence first (out[k] at stations, then between them)
            let mut last = 0;
            for k in 0..n {
                if self.station[k] {
                    out[k] = field.turbulence_at(&pos[k], t);
                    let (a, b) = (out[last], out[k]);
                    for j in last + 1..k {
                        out[j] = a + (b - a) * self.weight[j];
                    }
                    last = k;
                }
            }
        }
        for k in 0..n {
            out[k] = field.mean_at(&pos[k]) + field.gusts_at(&pos[k], t) + out[k];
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
