//! Importers: scenarios from other tools' formats.
//!
//! - [`movingai`]: the multi-agent path finding benchmark `.map` / `.scen`
//!   files of <https://movingai.com/benchmarks/>, as one shared grid roadmap.

pub mod movingai;
