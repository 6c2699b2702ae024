//! Pairwise validity tables (`cspace::build`): every cell pair and stage
//! transition of every robot pair, checked with continuous collision checks.
//!
//! Swept over robots × cells per robot, for discs (translation only) and for
//! rectangles that rotate along their paths, on one thread and on all cores,
//! so the parallel speed-up is measured in the same run as its baseline.
//! Throughput is cell pairs (the sum over robot pairs of cells_i × cells_j);
//! each cell pair costs one static check and up to three transition checks.
//!
//! Inputs come from [`paracord::model::synthetic`] with a fixed seed.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput};
use paracord::cspace::fixed_path as cspace;
use paracord::model::scenario::{CollisionModel, Scenario, ScenarioFile};
use paracord::model::synthetic;
use paracord::progress::Silent;

const SEED: u64 = 1;
const ROBOTS: [usize; 3] = [2, 3, 4];
const CELLS: [u32; 4] = [25, 50, 100, 200];

type Generator = fn(usize, u32, u64, CollisionModel) -> ScenarioFile;

/// Cell pairs of all robot pairs: the elements of one build.
fn cell_pairs(scenario: &Scenario) -> u64 {
    let cells: Vec<u64> = scenario
        .robots
        .iter()
        .map(|r| {
            paracord::model::cells::cell_count(r.path().map_or(0.0, |p| p.length()), r.speed, scenario.dt) + 1
        })
        .collect();
    let mut sum = 0;
    for i in 0..cells.len() {
        for j in i + 1..cells.len() {
            sum += cells[i] * cells[j];
        }
    }
    sum
}

fn pairwise_tables(c: &mut Criterion) {
    let bodies: [(&str, Generator); 2] = [
        ("disc", synthetic::crossing_star),
        ("polygon", synthetic::rotating_star),
    ];
    for (body, generate) in bodies {
        for (threads, label) in [(1usize, "1-thread"), (0, "all-cores")] {
            let mut group = c.benchmark_group(format!("pairwise_tables/{body}/{label}"));
            group
                .sample_size(10)
                .sampling_mode(SamplingMode::Flat)
                .warm_up_time(Duration::from_millis(500))
                .measurement_time(Duration::from_secs(2));
            for robots in ROBOTS {
                for cells in CELLS {
                    let file = generate(robots, cells, SEED, CollisionModel::Synchronous);
                    let scenario = match synthetic::validated(&file) {
                        Ok(s) => s,
                        Err(e) => panic!("synthetic scenario {} is invalid: {e}", file.name),
                    };
                    group.throughput(Throughput::Elements(cell_pairs(&scenario)));
                    group.bench_with_input(
                        BenchmarkId::from_parameter(format!("{robots}x{cells}")),
                        &scenario,
                        |b, s| b.iter(|| cspace::build(black_box(s), threads, &Silent)),
                    );
                }
            }
            group.finish();
        }
    }
}

criterion_group!(benches, pairwise_tables);
criterion_main!(benches);
