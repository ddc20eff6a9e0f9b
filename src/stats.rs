//! The crate's one quantile: nearest rank, the value at rank round((n − 1) q) of the ascending
//! order (0-based, halves rounded away from zero). So the median of an even count is the upper
//! of the two middle values, and q = 1 is the largest value.
//!
//! Every summary (timings, `--profile`), every robust depth (a box's median depth, a rim's top
//! quantile) and every spread of a shape measure goes through [`nearest_rank_index`].
use std::cmp::Ordering;

/// Values with a total order for quantiles: `f32` and `f64` by `total_cmp`.
pub trait TotalOrder: Copy {
    /// `total_cmp` of the two.
    fn total_order(&self, other: &Self) -> Ordering;
}

impl TotalOrder for f64 {
    fn total_order(&self, other: &Self) -> Ordering {
        self.total_cmp(other)
    }
}

impl TotalOrder for f32 {
    fn total_order(&self, other: &Self) -> Ordering {
        self.total_cmp(other)
    }
}

/// The 0-based rank of the `q` quantile of `len` values.
pub fn nearest_rank_index(len: usize, q: f64) -> usize {
    ((len - 1) as f64 * q).round() as usize
}

/// The `q` quantile of non-empty `values`, which it reorders (a selection, not a full sort).
/// Panics on an empty slice.
pub fn quantile<T: TotalOrder>(values: &mut [T], q: f64) -> T {
    let at = nearest_rank_index(values.len(), q);
    *values.select_nth_unstable_by(at, T::total_order).1
}

/// The median of non-empty `values`, which it reorders: `quantile(values, 0.5)`.
pub fn median<T: TotalOrder>(values: &mut [T]) -> T {
    quantile(values, 0.5)
}

/// The `q` quantile of values already in ascending order. Panics on an empty slice.
pub fn sorted_quantile<T: Copy>(sorted: &[T], q: f64) -> T {
    sorted[nearest_rank_index(sorted.len(), q)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_of_an_even_count_is_the_upper_middle_value() {
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 3.0);
        assert_eq!(median(&mut [3.0f32, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [7.0]), 7.0);
    }

    #[test]
    fn the_ends_are_the_smallest_and_largest_and_ranks_round_half_away() {
        let v: Vec<f64> = (0..11).map(f64::from).collect();
        assert_eq!(sorted_quantile(&v, 0.0), 0.0);
        assert_eq!(sorted_quantile(&v, 1.0), 10.0);
        assert_eq!(sorted_quantile(&v, 0.9), 9.0);
        // (4 − 1) × 0.5 = 1.5 rounds to rank 2.
        assert_eq!(nearest_rank_index(4, 0.5), 2);
        let mut shuffled = [10.0, 3.0, 7.0, 0.0, 5.0, 9.0, 1.0, 8.0, 2.0, 6.0, 4.0];
        assert_eq!(quantile(&mut shuffled, 0.25), sorted_quantile(&v, 0.25));
    }

    #[test]
    fn selection_and_sorting_agree_on_every_rank() {
        let values = [0.3, -1.0, 2.5, 2.5, 9.0, -4.0, 0.0, 1.0];
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        for q in [0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0] {
            assert_eq!(
                quantile(&mut values.clone(), q),
                sorted_quantile(&sorted, q)
            );
        }
    }
}
