//! A time series min/max-decimated into a fixed number of buckets ([`Line`]): every plotted
//! series of a run's outcome, in bounded memory.

/// Points per plotted series at most: 1,000 min/max buckets keep every excursion visible
/// on a ~900 px wide plot and keep the full 97,000-sample mission's page near 1 MB.
pub const MAX_POINTS_PER_SERIES: usize = 2000;

/// A series min/max-decimated by sample index into a fixed number of buckets over a known
/// range of samples, in bounded memory: each bucket keeps its lowest and highest point.
#[derive(Debug, Clone)]
pub struct Line {
    k0: u64,
    span: u64,
    buckets: Vec<Option<[(u64, f64, f64); 2]>>,
    /// Points pushed (finite ones).
    pub n: u64,
    /// The last point pushed.
    pub last: Option<(f64, f64)>,
    /// The running mean over windows of samples, when asked for ([`Line::with_mean`]).
    mean: Option<MeanBins>,
}

/// Sums over consecutive windows of `window` samples: `(Σx, Σy, n)` per window.
#[derive(Debug, Clone)]
struct MeanBins {
    window: u64,
    bins: Vec<(f64, f64, u32)>,
}

impl Line {
    /// A line over samples `k0..=k1`.
    pub fn new(k0: u64, k1: u64) -> Line {
        Line {
            k0,
            span: k1.saturating_sub(k0) + 1,
            buckets: vec![None; MAX_POINTS_PER_SERIES / 2],
            n: 0,
            last: None,
            mean: None,
        }
    }

    /// A line over samples `k0..=k1` that also keeps the mean over consecutive windows of
    /// `window` samples (a smoothed trace over the raw band): at most
    /// `MAX_POINTS_PER_SERIES / 2` windows, longer ones when the range needs more.
    pub fn with_mean(k0: u64, k1: u64, window: u64) -> Line {
        let mut l = Line::new(k0, k1);
        let max = (MAX_POINTS_PER_SERIES / 2) as u64;
        let window = window.max(1).max(l.span.div_ceil(max));
        l.mean = Some(MeanBins {
            window,
            bins: vec![(0.0, 0.0, 0); l.span.div_ceil(window) as usize],
        });
        l
    }

    /// The samples each point of [`Line::mean_points`] averages, if the line keeps a mean.
    pub fn mean_window(&self) -> Option<u64> {
        self.mean.as_ref().map(|m| m.window)
    }

    /// The window means `(mean x, mean y)` in sample order (windows without a point left
    /// out); empty if the line keeps no mean.
    pub fn mean_points(&self) -> Vec<(f64, f64)> {
        self.mean
            .iter()
            .flat_map(|m| m.bins.iter())
            .filter(|b| b.2 > 0)
            .map(|&(x, y, n)| (x / n as f64, y / n as f64))
            .collect()
    }

    /// Add the point `(x, y)` of sample `k` (non-finite values and samples outside the
    /// range are left out).
    pub fn push(&mut self, k: u64, x: f64, y: f64) {
        if !x.is_finite() || !y.is_finite() || k < self.k0 {
            return;
        }
        let b = ((k - self.k0) as u128 * self.buckets.len() as u128 / self.span as u128) as usize;
        let Some(slot) = self.buckets.get_mut(b) else {
            return;
        };
        self.n += 1;
        self.last = Some((x, y));
        if let Some(m) = &mut self.mean {
            if let Some(w) = m.bins.get_mut(((k - self.k0) / m.window) as usize) {
                *w = (w.0 + x, w.1 + y, w.2 + 1);
            }
        }
        match slot {
            None => *slot = Some([(k, x, y), (k, x, y)]),
            Some([lo, hi]) => {
                if y < lo.2 {
                    *lo = (k, x, y);
                }
                if y > hi.2 {
                    *hi = (k, x, y);
                }
            }
        }
    }

    /// The points, in sample order (a bucket's low and high point in the order they came).
    pub fn points(&self) -> Vec<(f64, f64)> {
        let mut v = Vec::with_capacity(self.buckets.len() * 2);
        for [lo, hi] in self.buckets.iter().flatten() {
            let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
            v.push((a.1, a.2));
            if b.0 != a.0 {
                v.push((b.1, b.2));
            }
        }
        v
    }

    /// The x of the first and the last point, if any.
    pub fn x_range(&self) -> Option<(f64, f64)> {
        let p = self.points();
        Some((p.first()?.0, p.last()?.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes_order_and_bound() {
        let n = 97_000u64;
        let mut line = Line::new(0, n - 1);
        for k in 0..n {
            let t = k as f64 * 0.01;
            let y = match k {
                12_345 => 50.0, // a one-sample spike must survive
                80_000 => -50.0,
                _ => (t * 0.3).sin(),
            };
            line.push(k, t, y);
        }
        let d = line.points();
        assert!(d.len() <= MAX_POINTS_PER_SERIES && d.len() >= MAX_POINTS_PER_SERIES / 2);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time order kept");
        assert!(d.contains(&(12_345.0 * 0.01, 50.0)) && d.contains(&(80_000.0 * 0.01, -50.0)));
        assert_eq!(line.n, n);
        // short series pass through; non-finite values are dropped
        let mut short = Line::new(0, 2);
        for (k, y) in [1.0, f64::NAN, 3.0].into_iter().enumerate() {
            short.push(k as u64, k as f64, y);
        }
        assert_eq!(short.points(), vec![(0.0, 1.0), (2.0, 3.0)]);
    }
}
