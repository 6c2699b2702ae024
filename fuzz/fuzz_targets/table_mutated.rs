//! Fuzz target `table_mutated`: the body is `bodies::table_mutated` (fuzz/bodies.rs), which
//! tests/offline/fuzz_corpus.rs also replays over fuzz/corpus/table_mutated/ on stable Rust.
#![no_main]

#[path = "../bodies.rs"]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::table_mutated(data));
