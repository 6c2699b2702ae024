//! The flat table file: serialising a solved table (`table::to_bytes`),
//! attaching to its bytes (`TableView::parse`: header and metadata only), and
//! the full body checksum (`TableView::verify_body`).
//!
//! Swept over table sizes from [`paracord::model::synthetic`] scenarios with a fixed
//! seed; the builds happen once, outside the measurement. Serialising and
//! verifying report bytes per second; attaching is reported per call, since
//! it does not read the body.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput};
use paracord::build::{self, BuildOptions, Built};
use paracord::model::scenario::CollisionModel;
use paracord::model::synthetic;
use paracord::progress::Silent;
use paracord::table::{self, TableView};

const SEED: u64 = 1;

/// Robots × cells per robot of the tables measured.
const SIZES: [(usize, u32); 4] = [(2, 200), (3, 50), (3, 100), (3, 200)];

struct Table {
    label: String,
    built: Built,
    bytes: Vec<u8>,
    /// How long one untimed `to_bytes` took, to size the measurement.
    write_time: Duration,
}

fn tables() -> Vec<Table> {
    SIZES
        .iter()
        .map(|&(robots, cells)| {
            let file = synthetic::crossing_star(robots, cells, SEED, CollisionModel::Synchronous);
            let scenario = match synthetic::validated(&file) {
                Ok(s) => s,
                Err(e) => panic!("synthetic scenario {} is invalid: {e}", file.name),
            };
            let built = match build::build(&scenario, BuildOptions { threads: 0 }, &Silent) {
                Ok(b) => b,
                Err(e) => panic!("{}: the build failed: {e}", file.name),
            };
            let t0 = Instant::now();
            let bytes = table::to_bytes(built.parts());
            let write_time = t0.elapsed();
            Table {
                label: format!("{robots}x{cells}"),
                built,
                bytes,
                write_time,
            }
        })
        .collect()
}

fn view(t: &Table) -> TableView<'_> {
    match TableView::parse(&t.bytes) {
        Ok(v) => v,
        Err(e) => panic!("table {} does not parse: {e}", t.label),
    }
}

fn table_write(c: &mut Criterion) {
    let tables = tables();

    let mut group = c.benchmark_group("table_write/to_bytes");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(500));
    for t in &tables {
        // Ten samples of at least one write each must fit.
        group.measurement_time(Duration::from_secs(3).max(t.write_time.mul_f64(12.0)));
        group.throughput(Throughput::Bytes(t.bytes.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(&t.label), t, |b, t| {
            b.iter(|| table::to_bytes(black_box(&t.built).parts()))
        });
    }
    group.finish();

    let mut group = c.benchmark_group("table_write/attach");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(1));
    for t in &tables {
        group.bench_with_input(BenchmarkId::from_parameter(&t.label), t, |b, t| {
            b.iter(|| match TableView::parse(black_box(&t.bytes)) {
                Ok(v) => v.states(),
                Err(e) => panic!("table {} does not parse: {e}", t.label),
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("table_write/verify_body");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for t in &tables {
        let v = view(t);
        group.throughput(Throughput::Bytes(t.bytes.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(&t.label), &v, |b, v| {
            b.iter(|| match black_box(v).verify_body() {
                Ok(()) => (),
                Err(e) => panic!("table {} fails its checksum: {e}", t.label),
            })
        });
    }
    group.finish();
}

criterion_group!(benches, table_write);
criterion_main!(benches);
