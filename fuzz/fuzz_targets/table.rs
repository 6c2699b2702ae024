//! Fuzz target `table`: the body is `bodies::table` (fuzz/bodies.rs), which
//! tests/offline/fuzz_corpus.rs also replays over fuzz/corpus/table/ on stable Rust.
#![no_main]

#[path = "../bodies.rs"]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::table(data));
