//! Fuzz target `messages`: the body is `bodies::messages` (fuzz/bodies.rs), which
//! tests/offline/fuzz_corpus.rs also replays over fuzz/corpus/messages/ on stable Rust.
#![no_main]

#[path = "../bodies.rs"]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::messages(data));
