//! `--shard I/N`: a deterministic share of a run's scenes, balanced by episode count, for
//! job arrays (Slurm's `SLURM_ARRAY_TASK_ID`, Kubernetes' `JOB_COMPLETION_INDEX`, a CI
//! matrix's index: all count from 0).

use serde::{Deserialize, Serialize};
use std::fmt;

/// One share of a run: index `index` of `count`, counted from 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This share's index, 0 ≤ index < count.
    pub index: usize,
    /// How many shares the run is cut into.
    pub count: usize,
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Shard, String> {
        let usage = "give I/N with 0 ≤ I < N, counted from 0 as SLURM_ARRAY_TASK_ID and \
                     JOB_COMPLETION_INDEX are (0/2 and 1/2 for two shards)";
        let (i, n) = s.split_once('/').ok_or_else(|| usage.to_string())?;
        let parse = |t: &str| t.trim().parse::<usize>().ok();
        match (parse(i), parse(n)) {
            (Some(index), Some(count)) if index < count => Ok(Shard { index, count }),
            _ => Err(usage.to_string()),
        }
    }
}

impl Shard {
    /// The indices of the scenes (given their episode counts, in run order) that fall to this
    /// shard, in run order. Largest scenes first, each to the shard with the fewest episodes so
    /// far (the lowest index on a tie): balanced, and the same on every machine.
    pub fn scenes(&self, episodes: &[usize]) -> Vec<usize> {
        let mut order: Vec<usize> = (0..episodes.len()).collect();
        order.sort_by(|&a, &b| episodes[b].cmp(&episodes[a]).then(a.cmp(&b)));
        let mut load = vec![0usize; self.count];
        let mut mine = Vec::new();
        for i in order {
            let to = (0..self.count)
                .min_by_key(|&s| (load[s], s))
                .expect("count ≥ 1");
            load[to] += episodes[i];
            if to == self.index {
                mine.push(i);
            }
        }
        mine.sort_unstable();
        mine
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses_with_the_fix() {
        assert_eq!("1/3".parse::<Shard>(), Ok(Shard { index: 1, count: 3 }));
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains("counted from 0"), "{e}");
        }
    }

    #[test]
    fn shards_cover_every_scene_once_and_balance_episodes() {
        let episodes = [21, 19, 20, 22, 18, 20, 21, 19, 20, 15];
        for count in 1..=4 {
            let mut seen = vec![0; episodes.len()];
            let mut loads = Vec::new();
            for index in 0..count {
                let mine = Shard { index, count }.scenes(&episodes);
                assert!(mine.windows(2).all(|w| w[0] < w[1]), "in run order");
                for &i in &mine {
                    seen[i] += 1;
                }
                loads.push(mine.iter().map(|&i| episodes[i]).sum::<usize>());
            }
            assert!(seen.iter().all(|&n| n == 1), "{count}: {seen:?}");
            let (lo, hi) = (loads.iter().min().unwrap(), loads.iter().max().unwrap());
            assert!(hi - lo <= 22, "{count}: {loads:?}");
        }
        assert!(Shard { index: 2, count: 3 }.scenes(&[5, 5]).is_empty());
    }
}
