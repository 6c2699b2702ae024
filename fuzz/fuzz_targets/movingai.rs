//! Fuzz target `movingai`: the body is `bodies::movingai` (fuzz/bodies.rs), which
//! tests/offline/fuzz_corpus.rs also replays over fuzz/corpus/movingai/ on stable Rust.
#![no_main]

#[path = "../bodies.rs"]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::movingai(data));
