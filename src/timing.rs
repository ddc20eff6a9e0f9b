//! The one summary of measured times (benchmarks and `--profile` runs).

/// Where the `q` quantile of `len` sorted values lies by the nearest-rank rule (the one rule
/// for the summaries here and for the grounder's measured heights and widths).
pub fn nearest_rank_index(len: usize, q: f64) -> usize {
    ((len - 1) as f64 * q).round() as usize
}

/// Mean, median, 90th percentile and maximum of a set of measurements (in their own unit).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Median (nearest rank).
    pub median: f64,
    /// 90th percentile (nearest rank).
    pub p90: f64,
    /// Largest.
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (NaN everywhere when there are none).
    pub fn of(values: &[f64]) -> Spread {
        if values.is_empty() {
            return Spread {
                mean: f64::NAN,
                median: f64::NAN,
                p90: f64::NAN,
                max: f64::NAN,
            };
        }
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let at = |f: f64| sorted[nearest_rank_index(sorted.len(), f)];
        Spread {
            mean: sorted.iter().sum::<f64>() / sorted.len() as f64,
            median: at(0.5),
            p90: at(0.9),
            max: at(1.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_of_one_to_ten() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        let s = Spread::of(&v);
        assert_eq!((s.mean, s.median, s.p90, s.max), (5.5, 6.0, 9.0, 10.0));
        assert!(Spread::of(&[]).mean.is_nan());
    }
}
