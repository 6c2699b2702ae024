//! The in-process part of getting a table: what an executor does with the
//! shared-memory sample once it has it (`TableLayout::parse` of the bytes in
//! place, then the first decision) against loading the table file
//! (`TableBuf::load`: read and checksum, then the first decision).
//!
//! Swept over tables of about 1 MB, 10 MB and 100 MB (3 robots, seeded
//! synthetic star crossings), built once outside the measurement; the file
//! is in the page cache. `paracord bench attach` measures the same between
//! real processes, with the iceoryx2 publisher, up to 1 GB.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput};
use paracord::bench::lookup::{bench_weights, decide, synthetic_table};
use paracord::table::{TableBuf, TableLayout};

const ROBOTS: usize = 3;
const CELLS: [u32; 3] = [35, 76, 165];

fn first_lookup(layout: &TableLayout, bytes: &[u8]) -> bool {
    matches!(
        decide(layout, bytes, &[0; ROBOTS], &bench_weights(ROBOTS), 0),
        Ok(Some(_))
    )
}

fn attach(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("paracord-bench-attach-criterion-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("cannot create {}: {e}", dir.display());
    }
    let tables: Vec<(String, Vec<u8>, PathBuf)> = CELLS
        .iter()
        .map(|&cells| {
            let bytes = match synthetic_table(ROBOTS, cells) {
                Ok(b) => b,
                Err(e) => panic!("building the {ROBOTS}x{cells} table failed: {e}"),
            };
            let path = dir.join(format!("{ROBOTS}x{cells}.table"));
            if let Err(e) = std::fs::write(&path, &bytes) {
                panic!("cannot write {}: {e}", path.display());
            }
            (format!("{ROBOTS}x{cells}"), bytes, path)
        })
        .collect();

    let mut group = c.benchmark_group("attach/parse_in_place");
    group
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    for (label, bytes, _) in &tables {
        group.bench_with_input(BenchmarkId::from_parameter(label), bytes, |b, bytes| {
            b.iter(|| match TableLayout::parse(black_box(bytes)) {
                Ok(layout) => first_lookup(&layout, bytes),
                Err(e) => panic!("table {label} does not parse: {e}"),
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("attach/load_file");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(3));
    for (label, bytes, path) in &tables {
        group.throughput(Throughput::Bytes(bytes.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(label), path, |b, path| {
            b.iter(|| match TableBuf::load(black_box(path)) {
                Ok(buf) => first_lookup(buf.layout(), buf.bytes()),
                Err(e) => panic!("table {label} does not load: {e}"),
            })
        });
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, attach);
criterion_main!(benches);
