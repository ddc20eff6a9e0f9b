//! Work spread over threads with its results in the input's order, so that what a run writes
//! does not depend on how many workers it had.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// `f` of every item on `jobs` threads (at least one, at most one per item); the results in the
/// items' order. Each worker takes the next item until none are left. A panic in `f` reaches
/// the caller.
pub fn map_in_order<T: Sync, R: Send>(
    items: &[T],
    jobs: usize,
    f: &(dyn Fn(&T) -> R + Sync),
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, items.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(i) else {
                        break;
                    };
                    let r = f(item);
                    results.lock().expect("no worker panics holding it")[i] = Some(r);
                }
            });
        }
    });
    results
        .into_inner()
        .expect("workers have finished")
        .into_iter()
        .map(|r| r.expect("every item ran"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_keep_the_items_order_for_any_number_of_workers() {
        let items: Vec<u64> = (0..37).collect();
        let serial = map_in_order(&items, 1, &|x| x * x);
        assert_eq!(serial, items.iter().map(|x| x * x).collect::<Vec<_>>());
        for jobs in [0, 2, 5, 64] {
            assert_eq!(
                map_in_order(&items, jobs, &|x| x * x),
                serial,
                "{jobs} workers"
            );
        }
        assert!(map_in_order(&[] as &[u64], 4, &|x| *x).is_empty());
    }
}
