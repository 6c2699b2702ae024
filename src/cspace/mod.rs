//! Coordination spaces (docs/design.md, "The model", "cylindrical structure"): the pairwise
//! validity tables that let the solvers look collisions up instead of
//! computing them. [`fixed_path`] cuts robots' paths into cells and tests
//! every pair of cells and stage motions; [`roadmap`] does the same over
//! roadmap cell graphs.

use std::sync::atomic::{AtomicUsize, Ordering};

pub mod fixed_path;
pub mod roadmap;

/// The thread count `threads` asks for: itself, or every core when it is 0.
/// Resolve it once per build: asking the system for its cores reads its
/// affinity mask and cgroup quota files, which can cost more than a small
/// pair's whole table.
pub(crate) fn thread_count(threads: usize) -> usize {
    if threads == 0 {
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
    } else {
        threads
    }
}

/// Runs `f(k, local)` for every work item `k` in `0..n` on `threads` threads
/// (at least one; see [`thread_count`]), each thread taking the next item
/// from a shared counter and keeping its own `local` state (e.g. geometry
/// counts), and returns what `f` returned, in order of `k`, with every
/// thread's final `local`.
///
/// The results do not depend on the thread count or on which thread ran
/// which item, as long as `f(k, _)`'s result depends on `k` only.
pub(crate) fn parallel_map<T, L, F>(threads: usize, n: usize, f: F) -> (Vec<T>, Vec<L>)
where
    T: Send,
    L: Default + Send,
    F: Fn(usize, &mut L) -> T + Sync,
{
    let next = AtomicUsize::new(0);
    let per_thread: Vec<(Vec<(usize, T)>, L)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads.max(1))
            .map(|_| {
                s.spawn(|| {
                    let mut local = L::default();
                    let mut done = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= n {
                            break;
                        }
                        done.push((k, f(k, &mut local)));
                    }
                    (done, local)
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| w.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
            .collect()
    });
    let mut results = Vec::with_capacity(n);
    let mut locals = Vec::with_capacity(per_thread.len());
    for (done, local) in per_thread {
        results.extend(done);
        locals.push(local);
    }
    // Every k was taken exactly once: sorting by k puts the results in place.
    results.sort_unstable_by_key(|(k, _)| *k);
    (results.into_iter().map(|(_, t)| t).collect(), locals)
}

#[cfg(test)]
mod tests {
    use super::{parallel_map, thread_count};

    #[test]
    fn parallel_map_returns_every_result_in_order_whatever_the_threads() {
        for threads in [0, 1, 2, 5] {
            let (out, counts) = parallel_map(thread_count(threads), 1000, |k, seen: &mut u64| {
                *seen += 1;
                k * k
            });
            assert_eq!(out, (0..1000).map(|k| k * k).collect::<Vec<_>>());
            assert_eq!(counts.iter().sum::<u64>(), 1000);
        }
        let (none, _) = parallel_map(3, 0, |k, _: &mut ()| k);
        assert!(none.is_empty());
    }
}
