//! The one summary of measured times (benchmarks and `--profile` runs).

use crate::stats::sorted_quantile;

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
        let at = |q: f64| sorted_quantile(&sorted, q);
        Spread {
            mean: sorted.iter().sum::<f64>() / sorted.len() as f64,
            median: at(0.5),
            p90: at(0.9),
            max: at(1.0),
        }
    }
}

/// Wall time a stage spent in each of its named steps, summed over its calls, in the order the
/// steps first ran (what `eval-proposals --profile` prints). Reading the clock costs tens of
/// nanoseconds, so stages keep these always.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepTimes {
    steps: Vec<Step>,
}

/// One step's sum in [`StepTimes`].
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// What the step does.
    pub name: &'static str,
    /// Its time over all calls.
    pub total: std::time::Duration,
    /// How many times it ran.
    pub calls: usize,
}

impl StepTimes {
    /// Adds the time since `started` to `step`.
    pub fn add(&mut self, step: &'static str, started: std::time::Instant) {
        self.add_duration(step, started.elapsed(), 1);
    }

    fn add_duration(&mut self, step: &'static str, d: std::time::Duration, calls: usize) {
        match self.steps.iter_mut().find(|s| s.name == step) {
            Some(s) => {
                s.total += d;
                s.calls += calls;
            }
            None => self.steps.push(Step {
                name: step,
                total: d,
                calls,
            }),
        }
    }

    /// These steps and `other`'s, summed by name.
    pub fn merged(mut self, other: &StepTimes) -> StepTimes {
        for s in &other.steps {
            self.add_duration(s.name, s.total, s.calls);
        }
        self
    }

    /// The steps.
    pub fn steps(&self) -> &[Step] {
        &self.steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_times_sum_by_name_in_first_run_order() {
        let started = std::time::Instant::now();
        let mut a = StepTimes::default();
        a.add("input", started);
        a.add("network", started);
        a.add("input", started);
        let mut b = StepTimes::default();
        b.add("grouping", started);
        b.add("network", started);
        let m = a.merged(&b);
        let names: Vec<(&str, usize)> = m.steps().iter().map(|s| (s.name, s.calls)).collect();
        assert_eq!(names, [("input", 2), ("network", 2), ("grouping", 1)]);
    }

    #[test]
    fn spread_of_one_to_ten() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        let s = Spread::of(&v);
        assert_eq!((s.mean, s.median, s.p90, s.max), (5.5, 6.0, 9.0, 10.0));
        assert!(Spread::of(&[]).mean.is_nan());
    }
}
