//! The fixed-path dynamic program (`solver::fixed_path::solve`) on a prebuilt
//! coordination space: one sweep over every joint state.
//!
//! Swept over robots and cells per robot; throughput is joint states, so
//! criterion reports states per second (the DP runs on one thread). The
//! largest sizes are 3 robots × 200 cells (8.1 M states) and 4 robots × 50
//! cells (6.8 M states). Inputs come from [`paracord::synthetic`] with a fixed
//! seed; the pairwise tables are built once, outside the measurement.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput};
use paracord::cspace;
use paracord::progress::Silent;
use paracord::scenario::CollisionModel;
use paracord::solver::fixed_path;
use paracord::synthetic;

const SEED: u64 = 1;

/// Robots and the cells per robot swept for them.
const SIZES: [(usize, &[u32]); 3] = [
    (2, &[100, 200, 500, 1000]),
    (3, &[25, 50, 100, 200]),
    (4, &[10, 20, 30, 50]),
];

fn dp(c: &mut Criterion) {
    for (robots, cells_list) in SIZES {
        let mut group = c.benchmark_group(format!("dp/{robots}-robots"));
        group
            .sample_size(10)
            .sampling_mode(SamplingMode::Flat)
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(5));
        for &cells in cells_list {
            let file = synthetic::crossing_star(robots, cells, SEED, CollisionModel::Synchronous);
            let scenario = match synthetic::validated(&file) {
                Ok(s) => s,
                Err(e) => panic!("synthetic scenario {} is invalid: {e}", file.name),
            };
            let cs = cspace::build(&scenario, 0, &Silent);
            group.throughput(Throughput::Elements(cs.states()));
            group.bench_with_input(BenchmarkId::from_parameter(cells), &cs, |b, cs| {
                b.iter(|| match fixed_path::solve(black_box(cs), &Silent) {
                    Ok(solution) => solution,
                    Err(e) => panic!("{}: the DP failed: {e}", file.name),
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, dp);
criterion_main!(benches);
