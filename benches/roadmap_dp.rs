//! The roadmap build (`roadmap::cspace::build` + `solver::roadmap::solve`):
//! three robots on an open 8×8 four-connected grid (262,144 joint states,
//! `benches/data/open-8x8-three.json`) and the bundled four-robot warehouse
//! (`scenarios/warehouse-four.json`). The larger input, four robots on
//! an 8×8 grid with shelves (7.3 M states, ~50 s), is timed by
//! `paracord bench roadmap` instead, which runs it once.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode, Throughput};
use paracord::cspace::roadmap as cspace;
use paracord::progress::Silent;
use paracord::solver::roadmap;

fn bench(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut g = c.benchmark_group("roadmap_build");
    g.sampling_mode(SamplingMode::Flat);
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(8));
    for file in [
        "benches/data/open-8x8-three.json",
        "scenarios/warehouse-four.json",
    ] {
        let scenario = match paracord::model::scenario::load(&root.join(file)) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let space = cspace::build(&scenario, 0, &Silent);
        g.throughput(Throughput::Elements(space.states()));
        let name = std::path::Path::new(file)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(file)
            .to_string();
        g.bench_function(format!("pairwise/{name}"), |b| {
            b.iter(|| cspace::build(black_box(&scenario), 0, &Silent))
        });
        g.bench_function(format!("dp/{name}"), |b| {
            b.iter(
                || match roadmap::solve(black_box(&space), scenario.loss, &Silent) {
                    Ok(s) => s,
                    Err(e) => panic!("{e}"),
                },
            )
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
