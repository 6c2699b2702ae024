//! Fuzz target `scenario`: the body is `bodies::scenario` (fuzz/bodies.rs), which
//! tests/offline/fuzz_corpus.rs also replays over fuzz/corpus/scenario/ on stable Rust.
#![no_main]

#[path = "../bodies.rs"]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::scenario(data));
