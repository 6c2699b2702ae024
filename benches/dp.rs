//! The fixed-path dynamic program (`solver::fixed_path::solve`) on a prebuilt
//! coordination space: one sweep over every joint state.
//!
//! Swept over robots and cells per robot; throughput is joint states, so
//! criterion reports states per second (the DP runs on one thread). The
//! largest sizes are 3 robots × 200 cells (8.1 M states) and 4 robots × 50
//! cells (6.8 M states). Inputs come from [`paracord::model::synthetic`] with a fixed
//! seed; the pairwise tables are built once, outside the measurement.
//!
//! Set `PARACORD_BENCH_SCENARIOS` to a directory to also write every scenario
//! measured here there as `<name>.json`, so the command-line program can be
//! timed end to end on the same inputs, e.g.
//! `PARACORD_BENCH_SCENARIOS=/tmp cargo bench --bench dp -- --list` writes
//! `/tmp/crossing-star-3x200-seed1.json`.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput};
use paracord::cspace::fixed_path as cspace;
use paracord::model::scenario::{CollisionModel, Scenario};
use paracord::model::synthetic;
use paracord::progress::Silent;
use paracord::solver::fixed_path;

const SEED: u64 = 1;

/// Robots and the cells per robot swept for them.
const SIZES: [(usize, &[u32]); 3] = [
    (2, &[100, 200, 500, 1000]),
    (3, &[25, 50, 100, 200]),
    (4, &[10, 20, 30, 50]),
];

/// Measurement time for sizes whose solve is quick; slow ones get enough for ten solves.
const MEASUREMENT: Duration = Duration::from_secs(5);

fn scenario(robots: usize, cells: u32) -> Scenario {
    let file = synthetic::crossing_star(robots, cells, SEED, CollisionModel::Synchronous);
    if let Some(dir) = std::env::var_os("PARACORD_BENCH_SCENARIOS") {
        let path = PathBuf::from(dir).join(format!("{}.json", file.name));
        let written = serde_json::to_string_pretty(&file)
            .map_err(std::io::Error::other)
            .and_then(|json| std::fs::write(&path, json + "\n"));
        if let Err(e) = written {
            panic!("PARACORD_BENCH_SCENARIOS: cannot write {}: {e}", path.display());
        }
    }
    match synthetic::validated(&file) {
        Ok(s) => s,
        Err(e) => panic!("synthetic scenario {} is invalid: {e}", file.name),
    }
}

fn dp(c: &mut Criterion) {
    for (robots, cells_list) in SIZES {
        let mut group = c.benchmark_group(format!("dp/{robots}-robots"));
        group
            .sample_size(10)
            .sampling_mode(SamplingMode::Flat)
            .warm_up_time(Duration::from_secs(1));
        for &cells in cells_list {
            let scenario = scenario(robots, cells);
            let cs = cspace::build(&scenario, 0, &Silent).expect("fixed paths");
            let solve = |cs: &cspace::CSpace| match fixed_path::solve(cs, 1, &Silent) {
                Ok(solution) => solution,
                Err(e) => panic!("{}: the DP failed: {e}", scenario.name),
            };
            // One untimed solve sizes the measurement so ten samples fit in it.
            let t0 = Instant::now();
            black_box(solve(&cs));
            group.measurement_time(MEASUREMENT.max(t0.elapsed().mul_f64(12.0)));
            group.throughput(Throughput::Elements(cs.states()));
            group.bench_with_input(BenchmarkId::from_parameter(cells), &cs, |b, cs| {
                b.iter(|| solve(black_box(cs)))
            });
        }
        group.finish();
    }
}

criterion_group!(benches, dp);
criterion_main!(benches);
