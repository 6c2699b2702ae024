//! Tests of the offline side through the real `paracord` binary and the
//! library: the planners' correctness properties against independent
//! references, the command-line contract and its JSON schemas, bad input,
//! plots, fleets of several groups, table sets, the fuzz corpora and the
//! virtual-time soak. (A few of them run a short real fleet, holding
//! `one_fleet_at_a_time` as every fleet test does.)
//!
//! One test binary (not one per file) so the suite links once: run one file's
//! tests with `scripts/test --test offline plots::`.

#[path = "../support/mod.rs"]
mod support;

mod bad_input;
mod cli_contract;
mod docs_links;
mod free_motion;
mod fuzz_corpus;
mod groups;
mod movingai_free;
mod navigation;
mod plots;
mod properties;
mod roadmap_properties;
mod roadmaps;
mod schema;
mod soak;
mod table_set;
