//! The executor's per-stage decision (`paracord::bench::lookup::decide`:
//! look up M(s), select by weights, the robot's action and target pose) on a
//! small table that stays in cache and a large one (8.1 M states, 176 MB)
//! where random states miss the caches.
//!
//! Each iteration decides at the next of 4096 seeded random joint states, so
//! criterion's time per iteration is the mean decision; `paracord bench
//! lookup` reports the percentiles of single decisions.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use paracord::bench::lookup::{bench_weights, decide, synthetic_table};
use paracord::model::synthetic::SplitMix64;
use paracord::table::TableLayout;

const ROBOTS: usize = 3;
const CELLS: [u32; 2] = [25, 200];
const STATES: usize = 4096;

fn lookup(c: &mut Criterion) {
    let mut group = c.benchmark_group("lookup/decide");
    group
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for cells in CELLS {
        let bytes = match synthetic_table(ROBOTS, cells) {
            Ok(b) => b,
            Err(e) => panic!("building the {ROBOTS}x{cells} table failed: {e}"),
        };
        let layout = match TableLayout::parse(&bytes) {
            Ok(l) => l,
            Err(e) => panic!("the {ROBOTS}x{cells} table does not parse: {e}"),
        };
        let per_robot: Vec<u32> = layout.meta().robots.iter().map(|r| r.cells).collect();
        let mut rng = SplitMix64::new(7);
        let states: Vec<Vec<u32>> = (0..STATES)
            .map(|_| per_robot.iter().map(|&n| rng.below(n as u64) as u32).collect())
            .collect();
        let weights = bench_weights(ROBOTS);
        group.bench_with_input(
            BenchmarkId::from_parameter(format!("{ROBOTS}x{cells}")),
            &states,
            |b, states| {
                let mut k = 0;
                b.iter(|| {
                    k = (k + 1) % STATES;
                    decide(&layout, &bytes, black_box(&states[k]), &weights, k % ROBOTS).is_ok()
                })
            },
        );
    }
    group.finish();
}

criterion_group!(benches, lookup);
criterion_main!(benches);
