//! The bodies of paracord's fuzz targets, one `pub fn NAME(data: &[u8])` per
//! target in `fuzz/fuzz_targets/NAME.rs`. The same file is included by the
//! main crate's `tests/offline/fuzz_corpus.rs`, which replays every file of
//! `fuzz/corpus/NAME/` through these functions on stable Rust; so a crash
//! found by the fuzzer and checked in stays a test.
//!
//! Each body either returns or panics; a panic (including a failed
//! assertion of the properties checked below) is a finding.
//!
//! - [`scenario`]: bytes → UTF-8 → scenario parse and validation; small
//!   scenarios are also built, and the built table must hold together
//!   everywhere it is probed (no lookup error, every walk reaches the goal).
//! - [`table`]: bytes → `TableView::parse`, as they are and with their
//!   lengths and checksums repaired; lookups, selection, walks and executor
//!   and tracker attach on whatever parses.
//! - [`table_mutated`]: a valid table, mutated structure-aware by the input
//!   (body words, metadata fields, the roadmap section's graphs, header
//!   fields), reassembled with correct checksums, then as [`table`].
//! - [`movingai`]: `.map` and `.scen` text (split at the first NUL byte)
//!   through the importer, and the scenario it makes through validation.
//! - [`messages`]: a fleet of executor and tracker machines on a real table,
//!   fed honest rounds mixed with arbitrary progress, control, commands,
//!   table offers, restarts and time jumps; every MOVE or HALT an executor
//!   sends must be what `decide` says for the joint state it names.

#![allow(dead_code)]

use std::sync::OnceLock;
use std::time::Duration;

use paracord::build::{build, BuildOptions};
use paracord::fleet::ipc::{command_kind, Command, Control, Progress};
use paracord::fleet::motion::{Faults, Resume, TrackOutput, TrackerMachine};
use paracord::fleet::stage::{decide, Clock, ExecOutput, ExecutorMachine};
use paracord::import::movingai;
use paracord::model::cells::{cell_count, RoadmapGeometry};
use paracord::model::scenario::{self, Route, Scenario, MAX_ROBOTS};
use paracord::progress::Silent;
use paracord::table::{
    self, select, ProblemKind, Section, ShapeMeta, TableLayout, TableLookupError, TableMeta, TableView,
    HEADER_LEN, MAGIC,
};

/// Scenarios at most this large (joint states) are built by [`scenario`].
pub const BUILD_STATES: u64 = 20_000;
/// ... with at most this many robots.
pub const BUILD_ROBOTS: usize = 4;
/// ... and at most this many joint transitions (states × Π (1 + steps out of
/// a robot's busiest cell)), which bounds the DP's work on roadmaps.
pub const BUILD_TRANSITIONS: u64 = 400_000;
/// Imported movingai scenarios at most this large are built by [`movingai`].
pub const IMPORT_BUILD_STATES: u64 = 2_500;

/// `control_kind` values (crate-private in `paracord::fleet::ipc`).
const CONTROL_WEIGHTS: u32 = 1;
const CONTROL_STOP: u32 = 2;
const CONTROL_REPLACE: u32 = 3;
/// `progress_status` values (MOVING and HALTED are crate-private).
const STATUS_DONE: u32 = 0;
const STATUS_MOVING: u32 = 1;
const STATUS_HALTED: u32 = 2;

// ---------------------------------------------------------------------------
// Reading the fuzz input.

/// The fuzz input, read front to back; past its end every read gives zeros.
pub struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Bytes<'a> {
        Bytes { data, at: 0 }
    }

    pub fn is_empty(&self) -> bool {
        self.at >= self.data.len()
    }

    /// What is not read yet.
    pub fn rest(&self) -> &'a [u8] {
        &self.data[self.at.min(self.data.len())..]
    }

    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at = self.at.saturating_add(1);
        b
    }

    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    pub fn u64(&mut self) -> u64 {
        (self.u32() as u64) | ((self.u32() as u64) << 32)
    }

    /// A number below `n` (0 when `n` is 0).
    pub fn below(&mut self, n: u64) -> u64 {
        if n == 0 {
            0
        } else if n <= 256 {
            self.u8() as u64 % n
        } else if n <= 1 << 16 {
            self.u16() as u64 % n
        } else {
            self.u64() % n
        }
    }

    /// A float, often one of the awkward ones.
    pub fn f64(&mut self) -> f64 {
        match self.u8() % 20 {
            0 => f64::NAN,
            1 => -1.0,
            2 => 0.0,
            3 => -0.0,
            4 => f64::INFINITY,
            5 => f64::NEG_INFINITY,
            6 => 1e-300,
            7 => 5e-324,
            8 => 1e300,
            9 => f64::MAX,
            10 | 11 => 1.0,
            12 => 2.0,
            13 => 0.5,
            14 => 10.0,
            15 => 1e-9,
            16 => 3.0,
            17 => (self.u8() as f64) / 16.0,
            _ => f64::from_bits(self.u64()),
        }
    }

    /// A u64, often one of the awkward ones, sometimes near `near`.
    pub fn u64_near(&mut self, near: u64) -> u64 {
        match self.u8() % 16 {
            0 => 0,
            1 => 1,
            2 => 2,
            3 => near,
            4 => near.wrapping_sub(1),
            5 => near.wrapping_add(1),
            6 => near.wrapping_mul(2),
            7 => near / 2,
            8 => u32::MAX as u64,
            9 => u64::MAX,
            10 => 1 << 31,
            11 => 1 << 32,
            12 => u16::MAX as u64,
            13 => near.wrapping_add(self.u8() as u64),
            14 => near.wrapping_sub(self.u8() as u64),
            _ => self.u64(),
        }
    }
}

fn clock(ns: u64) -> Clock {
    Clock {
        mono: Duration::from_nanos(ns),
        wall_ns: 1_000_000_000_000_000_000u64.saturating_add(ns),
    }
}

// ---------------------------------------------------------------------------
// Tables built once from bundled scenarios.

/// A bundled scenario's table, built once.
pub struct Fixture {
    pub name: &'static str,
    pub bytes: Vec<u8>,
}

const FIXTURE_SCENARIOS: [(&str, &str); 3] = [
    ("crossing.json", include_str!("../scenarios/crossing.json")),
    ("h-map.json", include_str!("../scenarios/h-map.json")),
    (
        "demo-three-crossing.json",
        include_str!("../scenarios/demo-three-crossing.json"),
    ),
];

/// Tables of crossing (fixed paths, 2 robots), h-map (roadmap, 2 robots),
/// demo-three-crossing (fixed paths, 3 robots, delay_robust) and the
/// navigation function of two-rooms for weights [1, 2] (free motion).
pub fn fixtures() -> &'static [Fixture] {
    static FIXTURES: OnceLock<Vec<Fixture>> = OnceLock::new();
    FIXTURES.get_or_init(|| {
        let nav = (
            "two-rooms.json (weights 1,2)",
            include_str!("../scenarios/two-rooms.json"),
            Some(vec![1, 2]),
        );
        FIXTURE_SCENARIOS
            .iter()
            .map(|(name, text)| (*name, *text, None))
            .chain([nav])
            .map(|(name, text, objective)| {
                let mut sc = scenario::parse(name, text).expect("a bundled scenario is valid");
                sc.objective = objective;
                let built =
                    build(&sc, BuildOptions { threads: 1 }, &Silent).expect("a bundled scenario builds");
                Fixture {
                    name,
                    bytes: table::to_bytes(built.parts()),
                }
            })
            .collect()
    })
}

/// A table taken apart: its metadata, body and (roadmap tables) cell graphs.
#[derive(Clone)]
struct Parts {
    meta: TableMeta,
    body: Vec<u8>,
    roadmaps: Option<Vec<RoadmapGeometry>>,
}

fn bincode_config() -> bincode::config::Configuration {
    bincode::config::standard()
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

fn pad8(x: u64) -> u64 {
    x.div_ceil(8) * 8
}

fn take_apart(bytes: &[u8]) -> Parts {
    let meta_len = u64_at(bytes, 16) as usize;
    let body_offset = u64_at(bytes, 24) as usize;
    let (meta, _): (TableMeta, usize) =
        bincode::serde::decode_from_slice(&bytes[HEADER_LEN..HEADER_LEN + meta_len], bincode_config())
            .expect("a built table's metadata decodes");
    let body = bytes[body_offset..].to_vec();
    let roadmaps = meta.sections.iter().find(|s| s.name == "roadmap").map(|s| {
        let range = s.offset as usize..(s.offset + s.len) as usize;
        let (g, _): (Vec<RoadmapGeometry>, usize) =
            bincode::serde::decode_from_slice(&body[range], bincode_config())
                .expect("roadmap section decodes");
        g
    });
    Parts { meta, body, roadmaps }
}

/// The bases [`table_mutated`] mutates: crossing, h-map and the two-rooms
/// navigation function.
fn mutation_bases() -> &'static [Parts] {
    static BASES: OnceLock<Vec<Parts>> = OnceLock::new();
    BASES.get_or_init(|| {
        let f = fixtures();
        [&f[0], &f[1], &f[3]]
            .iter()
            .map(|f| take_apart(&f.bytes))
            .collect()
    })
}

/// Header, metadata, padding and body, with lengths and checksums as the
/// writer makes them (docs/design.md, "Header").
fn assemble(meta: &[u8], body: &[u8]) -> Vec<u8> {
    let body_offset = pad8(HEADER_LEN as u64 + meta.len() as u64);
    let mut out = vec![0u8; HEADER_LEN];
    out.extend_from_slice(meta);
    out.resize(body_offset as usize, 0);
    out.extend_from_slice(body);
    out[..8].copy_from_slice(&MAGIC);
    out[8..12].copy_from_slice(&table::FORMAT_VERSION.to_le_bytes());
    out[12..16].copy_from_slice(&(HEADER_LEN as u32).to_le_bytes());
    out[16..24].copy_from_slice(&(meta.len() as u64).to_le_bytes());
    out[24..32].copy_from_slice(&body_offset.to_le_bytes());
    out[32..40].copy_from_slice(&(body.len() as u64).to_le_bytes());
    out[40..44].copy_from_slice(&crc32fast::hash(meta).to_le_bytes());
    out[44..48].copy_from_slice(&crc32fast::hash(body).to_le_bytes());
    seal_header(&mut out);
    out
}

/// Recomputes the header checksum (bytes 60..64, over 0..60).
fn seal_header(bytes: &mut [u8]) {
    let crc = crc32fast::hash(&bytes[..60]);
    bytes[60..64].copy_from_slice(&crc.to_le_bytes());
}

// ---------------------------------------------------------------------------
// Probing a table that parsed.

/// Every lookup of a parsed table, from the states `probe` picks (and the
/// start, the goal and the ends of the range); then an executor and a
/// tracker attached to it. `strict`: the table is a fresh build, so no
/// lookup may fail and its lists must be Pareto sets.
fn exercise(view: &TableView<'_>, probe: &[u8], strict: bool) {
    let meta = view.meta();
    let n = meta.robots.len();
    assert!((1..=MAX_ROBOTS).contains(&n), "{n} robots parsed");
    assert_eq!(meta.weights.len(), n);
    let states = view.states();
    assert_eq!(
        states,
        meta.robots.iter().map(|r| r.cells as u64).product::<u64>(),
        "states are the product of the cell counts"
    );
    let (start, goal) = (view.start_state(), view.goal_state());
    assert!(
        start < states && goal < states,
        "start {start}, goal {goal} of {states}"
    );
    for (r, rm) in meta.robots.iter().enumerate() {
        assert!(rm.cells >= 2);
        let g = view.goal_cell(r);
        assert!(g < rm.cells, "robot {r}: goal cell {g} of {}", rm.cells);
        assert_eq!(view.cell_of(goal, r), g);
        for c in [0, g, rm.cells - 1] {
            let _ = view.pose(r, c);
        }
    }
    assert!(view.state_index(&[]).is_err());
    let past: Vec<u32> = meta.robots.iter().map(|r| r.cells).collect();
    assert!(view.state_index(&past).is_err());
    let mut inp = Bytes::new(probe);
    let mut at = vec![start, goal, 0, states - 1, states, u64::MAX];
    for _ in 0..12 {
        if inp.is_empty() {
            break;
        }
        let x = inp.u64();
        at.push(if x & 1 == 0 { (x >> 1) % states } else { x >> 1 });
    }
    let weightings = [
        meta.weights.clone(),
        vec![1.0; n],
        (0..n).map(|_| inp.f64()).collect::<Vec<f64>>(),
    ];
    for &s in &at {
        probe_state(view, s, &weightings, strict);
    }
    attach(view, &mut inp);
}

fn probe_state(view: &TableView<'_>, s: u64, weightings: &[Vec<f64>], strict: bool) {
    let meta = view.meta();
    let n = meta.robots.len();
    let states = view.states();
    let range = view.entry_range(s);
    if s >= states {
        assert!(
            matches!(range, Err(TableLookupError::StateOutOfRange { .. })),
            "state {s} of {states}: {range:?}"
        );
        assert!(select::select(view, s, &weightings[0]).is_err());
        assert!(select::all_from(view, s).is_err());
        return;
    }
    let cells = view.cells(s);
    assert_eq!(cells.len(), n);
    assert_eq!(view.state_index(&cells), Ok(s), "cells {cells:?}");
    for (r, &c) in cells.iter().enumerate() {
        assert_eq!(view.cell_of(s, r), c);
        let _ = view.pose(r, c);
    }
    let range = match range {
        Ok(r) => r,
        Err(e) => {
            assert!(!strict, "a built table: state {s}: {e}");
            let _ = e.to_string();
            for w in weightings {
                assert!(select::select(view, s, w).is_err());
            }
            return;
        }
    };
    let count = range.end - range.start;
    // A navigation function's one entry per state has the state's index.
    let global = if view.navigation().is_some() {
        states
    } else {
        meta.entries
    };
    assert!(range.start <= range.end && range.end <= global);
    assert!(count <= meta.max_entries as u64);
    assert_eq!(view.entry_count(s), Ok(count));
    assert!(matches!(
        view.entry_index(s, count),
        Err(TableLookupError::EntryOutOfRange { .. })
    ));
    let mut lists = Vec::new();
    for e in 0..count.min(64) {
        let g = view.entry_index(s, e).expect("an entry in range");
        assert_eq!(g, range.start + e);
        let losses = view.losses(g);
        assert_eq!(losses.len(), n);
        lists.push(losses);
        match view.follow(s, e) {
            Ok(Some((s2, e2))) => {
                assert!(s2 < states, "successor {s2} of {states}");
                let c2 = view.entry_count(s2).expect("follow checked the successor's list");
                assert!(e2 < c2, "continuation {e2} of {c2}");
            }
            // With goal sets, any joint goal state may be home.
            Ok(None) => assert!(
                view.is_goal_state(s),
                "only a goal's entry halts everyone (state {s})"
            ),
            Err(err) => {
                assert!(!strict, "a built table: state {s} entry {e}: {err}");
                let _ = err.to_string();
            }
        }
    }
    if strict {
        for (k, a) in lists.iter().enumerate() {
            if k > 0 {
                assert!(
                    lists[k - 1] < *a,
                    "state {s}: entries sorted by loss vector, distinct"
                );
            }
            for b in &lists {
                let dominates = b != a && b.iter().zip(a).all(|(x, y)| x <= y);
                assert!(!dominates, "state {s}: {b:?} dominates {a:?}");
            }
        }
    }
    for w in weightings {
        match select::select(view, s, w) {
            Ok(Some(e)) => assert!(e < count),
            Ok(None) => assert_eq!(count, 0),
            Err(e) => panic!("select after a valid entry range: {e}"),
        }
        for (me, &cell) in cells.iter().enumerate() {
            match decide(view, s, me, cell, w) {
                Ok(Some(d)) => {
                    assert!(d.entry < count);
                    assert!(d.target < meta.robots[me].cells);
                    if !d.moves {
                        assert_eq!(d.target, cell, "a halt stays");
                    }
                }
                Ok(None) => assert_eq!(count, 0),
                Err(e) => {
                    assert!(!strict, "a built table: decide at state {s}: {e}");
                    let _ = e.to_string();
                }
            }
        }
    }
    if count > 0 {
        match select::all_from(view, s) {
            Ok(walks) => {
                assert_eq!(walks.len() as u64, count);
                for (e, w) in walks.iter().enumerate() {
                    assert_eq!(w.states.first(), Some(&s));
                    let last = *w.states.last().expect("a walk has states");
                    assert!(view.is_goal_state(last), "a walk ends at a goal (state {last})");
                    // Moves inside goal sets are free, so only without them
                    // does every stage of a walk cost someone.
                    let sum: u64 = w.losses.iter().map(|&l| l as u64).sum();
                    assert!(
                        view.goal_sets().is_some() || w.states.len() as u64 - 1 <= sum,
                        "a walk takes at most its losses' sum"
                    );
                    assert!(w.states.iter().all(|&x| x < states));
                    assert_eq!(w.losses, view.losses(range.start + e as u64));
                }
            }
            Err(e) => {
                assert!(!strict, "a built table: walks from state {s}: {e}");
                let _ = e.to_string();
            }
        }
    }
}

/// An executor and a tracker attached to a table, as the daemons attach: the
/// fleet reports the start state, the executor decides stage 1, the tracker
/// carries it out.
fn attach(view: &TableView<'_>, inp: &mut Bytes<'_>) {
    let meta = view.meta();
    let n = meta.robots.len();
    let me = inp.below(n as u64) as usize;
    let name = &meta.robots[me].name;
    let mut exec = ExecutorMachine::new(meta, name, None, clock(0)).expect("a robot of the table");
    let me = exec.robot();
    let start = view.start_state();
    for r in 0..n {
        let c = view.cell_of(start, r);
        exec.progress(
            Progress {
                robot: r as u32,
                cell: c,
                prev_cell: c,
                status: STATUS_DONE,
                sent_ns: clock(1).wall_ns,
                ..Progress::default()
            },
            clock(1),
        );
    }
    let mut sent = Vec::new();
    let heard = [Heard {
        seq: 0,
        weights: meta.weights.clone(),
    }];
    for t in [10_000_000u64, 5_000_000_000, 100_000_000_000] {
        exec.step(view, 1, clock(t), &mut |o| {
            if let ExecOutput::Send(c) = o {
                sent.push(c)
            } else {
                note(&o)
            }
        });
    }
    for c in &sent {
        check_command(view, me, c, &heard);
    }
    let mut outs = Vec::new();
    match TrackerMachine::new(
        meta,
        view.roadmaps(),
        me,
        Faults::default(),
        None,
        clock(0),
        &mut |o| outs.push(o),
    ) {
        Ok(mut t) => {
            for c in &sent {
                t.command(*c);
            }
            for ms in [0u64, 10, 250, 1_000, 10_000, 1_000_000] {
                t.step(clock(ms * 1_000_000), &mut |o| outs.push(o));
                let _ = t.pose(clock(ms * 1_000_000));
                let _ = t.wait(clock(ms * 1_000_000), Duration::from_millis(50));
            }
            check_track(meta, me, &outs);
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
}

fn note(o: &ExecOutput) {
    if let ExecOutput::Note(n) = o {
        let _ = n.to_string();
    }
}

/// A weights change an executor was told of (seq 0 with the table's defaults
/// stands for "no change").
#[derive(Clone)]
struct Heard {
    seq: u64,
    weights: Vec<f64>,
}

/// A command executor `me` sent: for its own robot, and a MOVE or HALT is
/// exactly what the table says at the joint state it names, under weights
/// it was told of with the sequence number it names.
fn check_command(view: &TableView<'_>, me: usize, c: &Command, heard: &[Heard]) {
    assert_eq!(c.robot as usize, me, "an executor commands only its own robot");
    match c.kind {
        command_kind::HALT_NOW => {}
        command_kind::MOVE | command_kind::HALT => {
            assert!(
                c.state < view.states(),
                "command for state {} of {}",
                c.state,
                view.states()
            );
            assert_ne!(c.state, view.goal_state(), "nothing is decided at the goal");
            assert_eq!(
                c.from_cell,
                view.cell_of(c.state, me),
                "from_cell is the robot's cell in the state"
            );
            let mut tried = 0;
            let ok = heard.iter().filter(|h| h.seq == c.weights_seq).any(|h| {
                tried += 1;
                matches!(
                    decide(view, c.state, me, c.from_cell, &h.weights),
                    Ok(Some(d)) if d.moves == (c.kind == command_kind::MOVE) && d.target == c.target_cell
                )
            });
            assert!(
                ok,
                "robot {me}: {} to cell {} at state {} (cells {:?}) under weights seq {} is not what the table says ({tried} weightings with that seq heard)",
                if c.kind == command_kind::MOVE { "MOVE" } else { "HALT" },
                c.target_cell,
                c.state,
                view.cells(c.state),
                c.weights_seq
            );
            if c.kind == command_kind::HALT {
                assert_eq!(c.target_cell, c.from_cell);
            }
        }
        k => panic!("command kind {k}"),
    }
}

/// A tracker reports only its own robot, at cells it has.
fn check_track(meta: &TableMeta, me: usize, outs: &[TrackOutput]) {
    let cells = meta.robots[me].cells;
    for o in outs {
        match o {
            TrackOutput::Progress(p) => {
                assert_eq!(p.robot as usize, me);
                assert!(
                    p.cell < cells && p.prev_cell < cells,
                    "tracker at cell {} of {cells}",
                    p.cell
                );
            }
            TrackOutput::Pose(p) => assert_eq!(p.robot as usize, me),
            TrackOutput::Note(n) => {
                let _ = n.to_string();
            }
        }
    }
}

/// Parses `bytes` both ways (layout, view) and probes whatever parses.
fn check_table_bytes(bytes: &[u8], probe: &[u8]) -> bool {
    let layout = TableLayout::parse(bytes);
    let view = TableView::parse(bytes);
    assert_eq!(layout.is_ok(), view.is_ok(), "layout {layout:?}");
    match (layout, view) {
        (Ok(layout), Ok(view)) => {
            assert!(layout.view(bytes).is_ok());
            assert!(layout.view(&bytes[..bytes.len() - 1]).is_err());
            // Debug text, so NaNs in the metadata compare equal.
            assert_eq!(format!("{:?}", layout.meta()), format!("{:?}", view.meta()));
            let _ = view.verify_body();
            exercise(&view, probe, false);
            true
        }
        (Err(e), _) => {
            let _ = e.to_string();
            false
        }
        _ => unreachable!(),
    }
}

// ---------------------------------------------------------------------------
// Target `scenario`.

/// Joint states of a validated scenario, as validation counts them, and an
/// upper bound on the joint transitions the DP considers.
pub fn scenario_size(sc: &Scenario) -> (u64, u64) {
    let roadmap = sc.robots.iter().any(|r| matches!(r.route, Route::Roadmap(_)));
    let mut states: u64 = 1;
    let mut transitions: u64 = 1;
    for r in &sc.robots {
        let (last, degree) = match &r.route {
            Route::Path(p) => (
                cell_count(p.length(), r.speed, sc.dt),
                if roadmap { 2 } else { 1 },
            ),
            Route::Roadmap(m) => {
                let interior: u64 = m
                    .map
                    .edges
                    .iter()
                    .map(|e| cell_count(e.path.length(), r.speed, sc.dt) - 1)
                    .sum();
                let mut deg = vec![0u64; m.map.nodes.len()];
                for e in &m.map.edges {
                    deg[e.from] += 1;
                    deg[e.to] += 1;
                }
                let max = deg.iter().copied().max().unwrap_or(0).max(2);
                ((m.map.nodes.len() as u64 + interior).saturating_sub(1), max)
            }
        };
        states = states.saturating_mul(last.saturating_add(1));
        transitions = transitions.saturating_mul(degree + 1);
    }
    (states, states.saturating_mul(transitions))
}

/// Builds a validated scenario and checks the table everywhere `probe` says.
fn build_and_check(sc: &Scenario, states: u64, probe: &[u8]) {
    let built = match build(sc, BuildOptions { threads: 1 }, &Silent) {
        Ok(b) => b,
        Err(e) => {
            let _ = e.to_string();
            return;
        }
    };
    assert_eq!(
        built.meta.states, states,
        "validation and the build count the same states"
    );
    let bytes = table::to_bytes(built.parts());
    let view = TableView::parse(&bytes).expect("a built table parses");
    view.verify_body().expect("a built table's body checksum holds");
    assert_eq!(view.meta().robots.len(), sc.robots.len());
    exercise(&view, probe, true);
}

/// Scenario text: parse and validate; build it when small.
pub fn scenario(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let sc = match scenario::parse("fuzz.json", text) {
        Ok(sc) => sc,
        Err(e) => {
            let _ = e.to_string();
            let _ = e.problems();
            return;
        }
    };
    let n = sc.robots.len();
    assert!((1..=MAX_ROBOTS).contains(&n));
    assert_eq!(sc.weights.len(), n);
    assert!(sc.weights.iter().all(|w| w.is_finite() && *w > 0.0));
    assert!(sc.dt.is_finite() && sc.dt > 0.0);
    let (states, transitions) = scenario_size(&sc);
    // More joint states than a table holds pass validation only as a fleet
    // that may split into groups (the build decides): every pair of robots
    // within the limit.
    let fits = |sub: &Scenario| scenario_size(sub).0 <= scenario::MAX_STATES;
    assert!(
        states <= scenario::MAX_STATES || (0..n).all(|a| (a + 1..n).all(|b| fits(&sc.subset(&[a, b])))),
        "validation let {states} states through"
    );
    if states <= BUILD_STATES && n <= BUILD_ROBOTS && transitions <= BUILD_TRANSITIONS {
        build_and_check(&sc, states, data);
    }
}

// ---------------------------------------------------------------------------
// Target `table`.

/// Arbitrary bytes as a table: as they are, then with the magic, version,
/// lengths and checksums made consistent with the bytes (so the fuzzer gets
/// past them to the metadata and section checks).
pub fn table(data: &[u8]) {
    check_table_bytes(data, data.get(data.len().saturating_sub(64)..).unwrap_or(&[]));
    if data.len() < HEADER_LEN {
        return;
    }
    let mut b = data.to_vec();
    let room = (b.len() - HEADER_LEN) as u64;
    let meta_len = u64_at(&b, 16) % (room + 1);
    let body_offset = pad8(HEADER_LEN as u64 + meta_len);
    if body_offset > b.len() as u64 {
        b.resize(body_offset as usize, 0);
    }
    let body_len = b.len() as u64 - body_offset;
    b[..8].copy_from_slice(&MAGIC);
    b[8..12].copy_from_slice(&table::FORMAT_VERSION.to_le_bytes());
    b[12..16].copy_from_slice(&(HEADER_LEN as u32).to_le_bytes());
    b[16..24].copy_from_slice(&meta_len.to_le_bytes());
    b[24..32].copy_from_slice(&body_offset.to_le_bytes());
    b[32..40].copy_from_slice(&body_len.to_le_bytes());
    let meta_crc = crc32fast::hash(&b[HEADER_LEN..HEADER_LEN + meta_len as usize]);
    b[40..44].copy_from_slice(&meta_crc.to_le_bytes());
    let body_crc = crc32fast::hash(&b[body_offset as usize..]);
    b[44..48].copy_from_slice(&body_crc.to_le_bytes());
    seal_header(&mut b);
    check_table_bytes(&b, data.get(..64).unwrap_or(&[]));
}

// ---------------------------------------------------------------------------
// Target `table_mutated`.

const SECTION_NAMES: [&str; 9] = [
    "offsets",
    "losses",
    "next",
    "actions",
    "poses",
    "roadmap",
    "navigation",
    "cost",
    "policy",
];

/// A value for a body word of `width` bytes that was `old`.
fn body_value(inp: &mut Bytes<'_>, old: u64, width: usize, meta: &TableMeta) -> u64 {
    let near = match inp.u8() % 4 {
        0 => meta.entries,
        1 => meta.states,
        2 => meta.max_entries as u64,
        _ => old,
    };
    let v = inp.u64_near(near);
    if width >= 8 {
        v
    } else {
        v & ((1u64 << (8 * width)) - 1)
    }
}

/// One structure-aware change of the metadata.
fn mutate_meta(inp: &mut Bytes<'_>, meta: &mut TableMeta) {
    let n = meta.robots.len().max(1);
    let r = inp.below(n as u64) as usize;
    match inp.u8() % 24 {
        0 => meta.states = inp.u64_near(meta.states),
        1 => meta.entries = inp.u64_near(meta.entries),
        2 => meta.max_entries = inp.u64_near(meta.max_entries as u64) as u32,
        3 => meta.dt = inp.f64(),
        4 => {
            if let Some(rm) = meta.robots.get_mut(r) {
                rm.cells = inp.u64_near(rm.cells as u64) as u32;
            }
        }
        5 => {
            if let Some(rm) = meta.robots.get_mut(r) {
                rm.speed = inp.f64();
            }
        }
        6 => {
            let v = inp.f64();
            if let Some(w) = meta.weights.get_mut(r) {
                *w = v;
            }
        }
        7 => {
            if inp.u8() & 1 == 0 {
                meta.weights.pop();
            } else {
                meta.weights.push(inp.f64());
            }
        }
        8 => match inp.u8() % 3 {
            0 => {
                meta.robots.pop();
            }
            1 => {
                if let Some(rm) = meta.robots.get(r).cloned() {
                    meta.robots.push(rm);
                }
            }
            _ => {
                if meta.robots.len() > 1 {
                    meta.robots.swap(0, r);
                }
            }
        },
        9 | 10 => {
            let k = inp.below(meta.sections.len() as u64) as usize;
            if let Some(s) = meta.sections.get_mut(k) {
                s.offset = inp.u64_near(s.offset);
            }
        }
        11 | 12 => {
            let k = inp.below(meta.sections.len() as u64) as usize;
            if let Some(s) = meta.sections.get_mut(k) {
                s.len = inp.u64_near(s.len);
            }
        }
        13 => {
            let k = inp.below(meta.sections.len() as u64) as usize;
            if k < meta.sections.len() {
                meta.sections.remove(k);
            }
        }
        14 => {
            let k = inp.below(meta.sections.len() as u64) as usize;
            let name = SECTION_NAMES[inp.below(SECTION_NAMES.len() as u64) as usize];
            let s = Section {
                name: name.to_string(),
                offset: inp.u64_near(0),
                len: inp.u64_near(0),
            };
            if inp.u8() & 1 == 0 {
                meta.sections.insert(k.min(meta.sections.len()), s);
            } else if let Some(old) = meta.sections.get_mut(k) {
                old.name = name.to_string();
            }
        }
        15 => {
            meta.problem = match meta.problem {
                ProblemKind::FixedPaths => ProblemKind::Roadmaps,
                ProblemKind::Roadmaps => ProblemKind::FixedPaths,
            }
        }
        16 => {
            if let Some(rm) = meta.robots.get_mut(r) {
                let k = inp.below(rm.path.len() as u64 + 1) as usize;
                match inp.u8() % 3 {
                    0 => rm.path.truncate(k),
                    1 => rm
                        .path
                        .insert(k.min(rm.path.len()), [inp.f64(), inp.f64(), inp.f64()]),
                    _ => {
                        let v = inp.f64();
                        let j = inp.below(3) as usize;
                        if let Some(w) = rm.path.get_mut(k) {
                            w[j] = v;
                        }
                    }
                }
            }
        }
        17 => {
            if let Some(rm) = meta.robots.get_mut(r) {
                rm.shape = match inp.u8() % 3 {
                    0 => ShapeMeta::Disc(inp.f64()),
                    1 => ShapeMeta::Polygon((0..inp.below(5)).map(|_| [inp.f64(), inp.f64()]).collect()),
                    _ => ShapeMeta::Polygon(vec![[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]),
                };
            }
        }
        18 => {
            let other = inp.below(n as u64) as usize;
            let name = meta.robots.get(other).map(|o| o.name.clone()).unwrap_or_default();
            if let Some(rm) = meta.robots.get_mut(r) {
                rm.name = if inp.u8() & 1 == 0 { name } else { String::new() };
            }
        }
        19 => meta.scenario_hash = inp.u64(),
        20 => meta.valid_states = inp.u64_near(meta.valid_states),
        21 => meta.build_seconds = inp.f64(),
        22 => meta.scenario = String::from_utf8_lossy(&[inp.u8(), inp.u8()]).into_owned(),
        _ => meta.built_by.clear(),
    }
}

/// One structure-aware change of a roadmap section's cell graphs.
fn mutate_roadmaps(inp: &mut Bytes<'_>, graphs: &mut Vec<RoadmapGeometry>) {
    let r = inp.below(graphs.len() as u64) as usize;
    let op = inp.u8() % 14;
    if op == 13 {
        if inp.u8() & 1 == 0 {
            graphs.pop();
        } else if let Some(g) = graphs.get(r).cloned() {
            graphs.push(g);
        }
        return;
    }
    let Some(g) = graphs.get_mut(r) else {
        return;
    };
    let cells = g.cells() as u64;
    match op {
        0 => g.start = inp.u64_near(g.start as u64) as u32,
        1 => g.goal = inp.u64_near(g.goal as u64) as u32,
        2 | 3 => {
            let k = inp.below(g.step_offsets.len() as u64) as usize;
            if let Some(o) = g.step_offsets.get_mut(k) {
                *o = inp.u64_near(*o as u64) as u32;
            }
        }
        4 => {
            if inp.u8() & 1 == 0 {
                g.step_offsets.pop();
            } else {
                let last = g.step_offsets.last().copied().unwrap_or(0);
                g.step_offsets.push(inp.u64_near(last as u64) as u32);
            }
        }
        5 | 6 => {
            let k = inp.below(g.steps.len() as u64) as usize;
            let to_cells = inp.u8() & 1 == 1;
            if let Some(s) = g.steps.get_mut(k) {
                s.to = inp.u64_near(if to_cells { cells } else { s.to as u64 }) as u32;
            }
        }
        7 => {
            let k = inp.below(g.steps.len() as u64) as usize;
            let edges = g.edges.len() as u64;
            if let Some(s) = g.steps.get_mut(k) {
                s.edge = inp.u64_near(edges) as u32;
            }
        }
        8 => {
            let k = inp.below(g.steps.len() as u64) as usize;
            let v = inp.f64();
            if let Some(s) = g.steps.get_mut(k) {
                if inp.u8() & 1 == 0 {
                    s.from_arc = v;
                } else {
                    s.to_arc = v;
                }
            }
        }
        9 => {
            let k = inp.below(g.steps.len() as u64) as usize;
            if inp.u8() & 1 == 0 {
                if k < g.steps.len() {
                    g.steps.remove(k);
                }
            } else if let Some(s) = g.steps.get(k).copied() {
                g.steps.insert(k, s);
            }
        }
        10 => {
            let k = inp.below(g.edges.len() as u64) as usize;
            if let Some(e) = g.edges.get_mut(k) {
                match inp.u8() % 3 {
                    0 => e.truncate(inp.below(3) as usize),
                    1 => e.push([inp.f64(), inp.f64(), inp.f64()]),
                    _ => {
                        let j = inp.below(e.len() as u64) as usize;
                        let v = inp.f64();
                        if let Some(w) = e.get_mut(j) {
                            w[(v.to_bits() % 3) as usize] = v;
                        }
                    }
                }
            }
        }
        11 => {
            let k = inp.below(g.node_at.len() as u64) as usize;
            let v = inp.f64();
            if let Some(p) = g.node_at.get_mut(k) {
                p[k % 2] = v;
            }
        }
        _ => {
            if inp.u8() & 1 == 0 {
                g.nodes.pop();
            } else {
                g.nodes.push(String::new());
                g.node_at.push([0.0, 0.0]);
            }
        }
    }
}

/// A valid table (crossing or h-map, chosen by the first byte) changed by a
/// program read from the input, reassembled with correct lengths and
/// checksums (unless the program says otherwise); the bytes left over pick
/// the states probed.
pub fn table_mutated(data: &[u8]) {
    let mut inp = Bytes::new(data);
    let bases = mutation_bases();
    let base = &bases[inp.u8() as usize % bases.len()];
    let mut meta = base.meta.clone();
    let mut body = base.body.clone();
    let mut graphs = base.roadmaps.clone();
    let mut graphs_changed = false;
    let mut meta_writes: Vec<(u64, u8)> = Vec::new();
    let mut header_writes: Vec<(usize, u64)> = Vec::new();
    let mut break_crc = [false; 3];
    let ops = inp.u8() % 12 + 1;
    for _ in 0..ops {
        match inp.u8() % 16 {
            // Body words, by section (the base's section table, so writes
            // land where the section was even when the metadata now lies).
            0..=6 => {
                let name = SECTION_NAMES[inp.below(SECTION_NAMES.len() as u64) as usize];
                let Some(sec) = base.meta.sections.iter().find(|s| s.name == name) else {
                    continue;
                };
                let natural = match name {
                    "offsets" | "losses" | "navigation" | "cost" => 4,
                    "next" | "policy" => 2,
                    "poses" => 8,
                    _ => 1,
                };
                let width = if inp.u8().is_multiple_of(4) {
                    [1, 2, 4, 8][inp.below(4) as usize]
                } else {
                    natural
                };
                let elems = (sec.len / natural as u64).max(1);
                let at = (sec.offset + inp.below(elems) * natural as u64) as usize;
                if at + width > body.len() {
                    continue;
                }
                if name == "poses" && width == 8 {
                    let v = inp.f64();
                    body[at..at + 8].copy_from_slice(&v.to_le_bytes());
                    continue;
                }
                let mut old = [0u8; 8];
                old[..width].copy_from_slice(&body[at..at + width]);
                let v = body_value(&mut inp, u64::from_le_bytes(old), width, &meta);
                body[at..at + width].copy_from_slice(&v.to_le_bytes()[..width]);
            }
            7 | 8 => mutate_meta(&mut inp, &mut meta),
            9 | 10 => {
                if let Some(g) = graphs.as_mut() {
                    mutate_roadmaps(&mut inp, g);
                    graphs_changed = true;
                }
            }
            11 => meta_writes.push((inp.u16() as u64, inp.u8())),
            12 => {
                let at = [8, 12, 16, 24, 32, 48, 56][inp.below(7) as usize];
                let v = inp.u64_near(match at {
                    16 => 4096,
                    32 => body.len() as u64,
                    _ => 64,
                });
                header_writes.push((at, v));
            }
            13 => {
                let k = inp.u16() as usize;
                if inp.u8() & 1 == 0 {
                    body.truncate(body.len().saturating_sub(k % 64));
                } else {
                    body.resize(body.len() + k % 64, 0);
                }
            }
            14 => {
                // Copy one stretch of the body over another (duplicated lists).
                let len = body.len();
                let (from, to, k) = (
                    inp.below(len as u64) as usize,
                    inp.below(len as u64) as usize,
                    inp.below(64) as usize,
                );
                let k = k.min(len - from).min(len - to);
                body.copy_within(from..from + k, to);
            }
            _ => break_crc[inp.below(3) as usize] = true,
        }
    }
    if graphs_changed {
        // The roadmap section is the body's last: re-encode it in place.
        let g = graphs.as_ref().expect("changed graphs exist");
        let encoded = bincode::serde::encode_to_vec(g, bincode_config()).expect("graphs encode");
        if let Some(sec) = base.meta.sections.iter().find(|s| s.name == "roadmap") {
            let at = (sec.offset as usize).min(body.len());
            body.truncate(at);
            body.extend_from_slice(&encoded);
            if let Some(s) = meta.sections.iter_mut().find(|s| s.name == "roadmap") {
                if s.offset == sec.offset {
                    s.len = encoded.len() as u64;
                }
            }
        }
    }
    let mut meta_bytes = bincode::serde::encode_to_vec(&meta, bincode_config()).expect("metadata encodes");
    for &(at, b) in &meta_writes {
        if !meta_bytes.is_empty() {
            let k = (at % meta_bytes.len() as u64) as usize;
            meta_bytes[k] = b;
        }
    }
    let mut bytes = assemble(&meta_bytes, &body);
    for &(at, v) in &header_writes {
        let w = if matches!(at, 8 | 12 | 56) { 4 } else { 8 };
        bytes[at..at + w].copy_from_slice(&v.to_le_bytes()[..w]);
        seal_header(&mut bytes);
    }
    for (k, &broken) in break_crc.iter().enumerate() {
        if broken {
            let at = [60, 40, 44][k];
            bytes[at] ^= 0x5a;
            if k > 0 {
                seal_header(&mut bytes);
            }
        }
    }
    let parsed = check_table_bytes(&bytes, inp.rest());
    if parsed && !break_crc[2] {
        let view = TableView::parse(&bytes).expect("parsed just now");
        assert!(view.verify_body().is_ok(), "the body checksum was recomputed");
    }
}

// ---------------------------------------------------------------------------
// Target `movingai`.

/// `.map` text, a NUL byte, `.scen` text: parsed and imported with a few
/// agent counts; what the importer makes must validate (unless too large).
pub fn movingai(data: &[u8]) {
    let (map, scen) = match data.iter().position(|&b| b == 0) {
        Some(k) => (&data[..k], &data[k + 1..]),
        None => (data, &[][..]),
    };
    let map_text = String::from_utf8_lossy(map);
    let scen_text = String::from_utf8_lossy(scen);
    let map = movingai::parse_map("fuzz.map", &map_text);
    let scen = movingai::parse_scen("fuzz.scen", &scen_text);
    let (map, scen) = match (map, scen) {
        (Ok(m), Ok(s)) => (m, s),
        (m, s) => {
            if let Err(e) = m {
                let _ = e.to_string();
            }
            if let Err(e) = s {
                let _ = e.to_string();
            }
            return;
        }
    };
    assert!(!scen.is_empty());
    let mut counts = vec![0, 1, 2, scen.len(), scen.len() + 1, MAX_ROBOTS + 1];
    counts.sort_unstable();
    counts.dedup();
    let mut built = false;
    for agents in counts {
        for prune in [true, false] {
            let options = movingai::ImportOptions { prune };
            let file = match movingai::to_scenario("fuzz", &map, &scen, agents, &options) {
                Ok(f) => f,
                Err(e) => {
                    let _ = e.to_string();
                    continue;
                }
            };
            assert!(
                agents >= 1 && agents <= scen.len().min(MAX_ROBOTS),
                "{agents} agents imported"
            );
            let json = serde_json::to_string(&file).expect("a scenario file serialises");
            match scenario::parse("fuzz.json", &json) {
                Ok(sc) => {
                    assert_eq!(sc.robots.len(), agents);
                    let (states, transitions) = scenario_size(&sc);
                    if !built && prune && states <= IMPORT_BUILD_STATES && transitions <= BUILD_TRANSITIONS {
                        built = true;
                        build_and_check(&sc, states, data);
                    }
                }
                Err(e) => {
                    // Only the size of the coordination space may stop an import.
                    let problems = e.problems();
                    assert!(
                        !problems.is_empty() && problems.iter().all(|p| p.message.contains("joint states")),
                        "an imported scenario does not validate: {e}"
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Target `messages`.

/// One robot's executor and tracker, and what was heard.
struct Robot {
    exec: ExecutorMachine,
    exited: bool,
    heard: Vec<Heard>,
    tracker: TrackerMachine,
    /// Commands sent to the tracker, not delivered yet.
    inbox: Vec<Command>,
    last_cmd: Option<Command>,
}

/// A fleet on a real table (first byte: crossing, h-map or
/// demo-three-crossing), driven by a program read from the input.
pub fn messages(data: &[u8]) {
    let mut inp = Bytes::new(data);
    let fx = &fixtures()[inp.below(fixtures().len() as u64) as usize];
    let view = TableView::parse(&fx.bytes).expect("a fixture parses");
    let meta = view.meta();
    let n = meta.robots.len();
    let silence = match inp.u8() % 4 {
        0 => None,
        1 => Some(Duration::from_millis(inp.u16() as u64)),
        2 => Some(Duration::ZERO),
        _ => Some(Duration::from_secs(2)),
    };
    let mut now: u64 = 0;
    let mut progress_log: Vec<Progress> = Vec::new();
    let mut robots: Vec<Robot> = Vec::with_capacity(n);
    for r in 0..n {
        let exec = ExecutorMachine::new(meta, &meta.robots[r].name, silence, clock(now)).expect("a robot");
        let mut outs = Vec::new();
        let tracker = TrackerMachine::new(
            meta,
            view.roadmaps(),
            r,
            Faults::default(),
            None,
            clock(now),
            &mut |o| outs.push(o),
        )
        .expect("a fixture robot has a usable ground");
        check_track(meta, r, &outs);
        progress_log.extend(outs.iter().filter_map(|o| match o {
            TrackOutput::Progress(p) => Some(*p),
            _ => None,
        }));
        robots.push(Robot {
            exec,
            exited: false,
            heard: vec![Heard {
                seq: 0,
                weights: meta.weights.clone(),
            }],
            tracker,
            inbox: Vec::new(),
            last_cmd: None,
        });
    }
    // Every executor hears every start report.
    deliver_progress(&mut robots, &progress_log, now);
    let mut version = 1u64;
    let mut steps = 0;
    while !inp.is_empty() && steps < 2_000 {
        steps += 1;
        let r = inp.below(n as u64) as usize;
        match inp.u8() % 20 {
            // Honest rounds: executors step, trackers carry the commands out
            // and everyone hears the reports.
            0..=5 => {
                let ms = [1u64, 10, 100, 250, 500, 1_000][inp.below(6) as usize];
                for _ in 0..1 + inp.below(8) {
                    now = now.saturating_add(ms * 1_000_000);
                    round(&view, &mut robots, &mut progress_log, now, version);
                }
            }
            6 => now = now.saturating_add(inp.u32() as u64 * 1_000),
            7 => now = now.saturating_add(inp.u64_near(1_000_000_000) % (1 << 50)),
            // Arbitrary progress, to one executor or to all.
            8 | 9 => {
                let p = Progress {
                    stage_done: inp.u64_near(progress_log.last().map_or(0, |p| p.stage_done)),
                    robot: if inp.u8().is_multiple_of(8) {
                        inp.u32()
                    } else {
                        inp.below(n as u64 + 1) as u32
                    },
                    cell: inp.u64_near(3) as u32 % if inp.u8() & 1 == 0 { 64 } else { u32::MAX },
                    prev_cell: inp.u64_near(2) as u32 % 64,
                    status: if inp.u8().is_multiple_of(8) {
                        inp.u32()
                    } else {
                        inp.below(3) as u32
                    },
                    arc: inp.f64(),
                    x: inp.f64(),
                    y: inp.f64(),
                    theta: inp.f64(),
                    sent_ns: clock(now).wall_ns.wrapping_add(inp.u64_near(0)),
                };
                if inp.u8() & 1 == 0 {
                    robots[r].exec.progress(p, clock(now));
                } else {
                    deliver_progress(&mut robots, &[p], now);
                }
            }
            // A replay of an earlier report (duplicated, reordered, stale).
            10 => {
                if !progress_log.is_empty() {
                    let p = progress_log[inp.below(progress_log.len() as u64) as usize];
                    deliver_progress(&mut robots, &[p], now);
                }
            }
            // A control message, to one executor or to all.
            11 | 12 => {
                let mut c = Control {
                    seq: inp.u64_near(1),
                    apply_at_stage: inp.u64_near(3),
                    kind: if inp.u8().is_multiple_of(8) {
                        inp.u32()
                    } else {
                        [CONTROL_WEIGHTS, CONTROL_WEIGHTS, CONTROL_STOP, CONTROL_REPLACE]
                            [inp.below(4) as usize]
                    },
                    count: if inp.u8().is_multiple_of(4) {
                        inp.u32() % 10
                    } else {
                        n as u32
                    },
                    path_len: inp.u32(),
                    ..Control::default()
                };
                for w in c.weights.iter_mut() {
                    *w = inp.f64();
                }
                let all = inp.u8() & 1 == 0;
                for (k, rb) in robots.iter_mut().enumerate() {
                    if (all || k == r) && !rb.exited {
                        if c.kind == CONTROL_WEIGHTS && c.count as usize == n {
                            rb.heard.push(Heard {
                                seq: c.seq,
                                weights: c.weights[..n].to_vec(),
                            });
                        }
                        let mut outs = Vec::new();
                        rb.exec.control(&c, clock(now), &mut |o| outs.push(o));
                        handle_exec_outputs(&view, k, rb, outs);
                    }
                }
            }
            // A table offered: the same, another scenario, renamed or
            // reordered robots, another fixture's.
            13 => {
                let mut m = match inp.u8() % 3 {
                    0 => meta.clone(),
                    1 => TableView::parse(&fixtures()[inp.below(fixtures().len() as u64) as usize].bytes)
                        .expect("a fixture parses")
                        .meta()
                        .clone(),
                    _ => meta.clone(),
                };
                match inp.u8() % 4 {
                    0 => m.scenario_hash ^= 1 << inp.below(64),
                    1 => {
                        let k = inp.below(m.robots.len() as u64) as usize;
                        m.robots[k].name.push('x');
                    }
                    2 => {
                        m.robots.reverse();
                    }
                    _ => {}
                }
                version = version.wrapping_add(1);
                let rb = &mut robots[r];
                let mut outs = Vec::new();
                rb.exec.offer_table(&m, version, &mut |o| outs.push(o));
                handle_exec_outputs(&view, r, rb, outs);
            }
            // One executor steps alone; its commands wait for its tracker.
            14 => step_exec(&view, r, &mut robots[r], now, version),
            // An arbitrary command to a tracker, then it steps.
            15 => {
                let stage_done = robots[r].tracker.stage_done();
                let c = Command {
                    stage: inp.u64_near(stage_done.saturating_add(1)),
                    state: inp.u64(),
                    robot: r as u32,
                    kind: if inp.u8().is_multiple_of(8) {
                        inp.u32()
                    } else {
                        inp.below(3) as u32
                    },
                    from_cell: inp.u64_near(robots[r].tracker.cell() as u64) as u32,
                    target_cell: inp.u64_near(robots[r].tracker.cell() as u64 + 1) as u32,
                    x: inp.f64(),
                    y: inp.f64(),
                    theta: inp.f64(),
                    speed: inp.f64(),
                    dt: inp.f64(),
                    ..Command::default()
                };
                robots[r].tracker.command(c);
                step_tracker(meta, r, &mut robots, &mut progress_log, now);
            }
            // A tracker steps (carrying out what it was sent) and reports.
            16 => {
                let inbox = std::mem::take(&mut robots[r].inbox);
                for c in inbox {
                    robots[r].tracker.command(c);
                }
                step_tracker(meta, r, &mut robots, &mut progress_log, now);
            }
            // A tracker restarts where its journal says (its robot's last
            // report, or an arbitrary place), and the command history
            // gives it its executor's last command (or an arbitrary one).
            17 => {
                let here = (robots[r].tracker.stage_done(), robots[r].tracker.cell());
                let prev = progress_log
                    .iter()
                    .rev()
                    .find(|p| p.robot as usize == r)
                    .map_or(here.1, |p| p.prev_cell);
                let resume = if inp.u8() & 1 == 0 {
                    Some(Resume {
                        stage_done: here.0,
                        cell: here.1,
                        prev_cell: prev,
                    })
                } else {
                    Some(Resume {
                        stage_done: inp.u64_near(here.0),
                        cell: inp.u64_near(here.1 as u64) as u32,
                        prev_cell: inp.u64_near(prev as u64) as u32,
                    })
                };
                let last = if inp.u8() & 1 == 0 {
                    robots[r].last_cmd
                } else {
                    Some(Command {
                        stage: inp.u64_near(here.0.saturating_add(1)),
                        robot: r as u32,
                        kind: inp.below(4) as u32,
                        from_cell: inp.u64_near(here.1 as u64) as u32,
                        target_cell: inp.u64_near(here.1 as u64 + 1) as u32,
                        speed: inp.f64(),
                        ..Command::default()
                    })
                };
                let mut outs = Vec::new();
                let t = TrackerMachine::new(
                    meta,
                    view.roadmaps(),
                    r,
                    Faults::default(),
                    resume,
                    clock(now),
                    &mut |o| outs.push(o),
                )
                .expect("a fixture robot has a usable ground");
                check_track(meta, r, &outs);
                robots[r].tracker = t;
                if let Some(c) = last {
                    robots[r].tracker.command(c);
                }
                robots[r].inbox.clear();
                let ps: Vec<Progress> = outs
                    .iter()
                    .filter_map(|o| match o {
                        TrackOutput::Progress(p) => Some(*p),
                        _ => None,
                    })
                    .collect();
                progress_log.extend(&ps);
                deliver_progress(&mut robots, &ps, now);
            }
            // An executor restarts and hears each robot's newest report again.
            18 => {
                let rb = &mut robots[r];
                rb.exec =
                    ExecutorMachine::new(meta, &meta.robots[r].name, silence, clock(now)).expect("a robot");
                rb.exited = false;
                rb.heard.truncate(1);
                let mut newest: Vec<Option<Progress>> = vec![None; n];
                for p in &progress_log {
                    if let Some(slot) = newest.get_mut(p.robot as usize) {
                        if slot.is_none_or(|q| q.stage_done <= p.stage_done) {
                            *slot = Some(*p);
                        }
                    }
                }
                for p in newest.into_iter().flatten() {
                    rb.exec.progress(p, clock(now));
                }
            }
            _ => {
                let rb = &mut robots[r];
                if !rb.exited {
                    let mut outs = Vec::new();
                    rb.exec.signal(clock(now), &mut |o| outs.push(o));
                    handle_exec_outputs(&view, r, rb, outs);
                }
            }
        }
    }
}

fn deliver_progress(robots: &mut [Robot], ps: &[Progress], now: u64) {
    for rb in robots.iter_mut() {
        for p in ps {
            rb.exec.progress(*p, clock(now));
        }
    }
}

fn handle_exec_outputs(view: &TableView<'_>, r: usize, rb: &mut Robot, outs: Vec<ExecOutput>) {
    for o in outs {
        match o {
            ExecOutput::Send(c) => {
                check_command(view, r, &c, &rb.heard);
                rb.inbox.push(c);
                rb.last_cmd = Some(c);
            }
            ExecOutput::Note(n) => {
                let _ = n.to_string();
            }
            ExecOutput::Exit(_) => rb.exited = true,
        }
    }
}

fn step_exec(view: &TableView<'_>, r: usize, rb: &mut Robot, now: u64, version: u64) {
    if rb.exited {
        return;
    }
    let mut outs = Vec::new();
    rb.exec.step(view, version, clock(now), &mut |o| outs.push(o));
    handle_exec_outputs(view, r, rb, outs);
}

fn step_tracker(meta: &TableMeta, r: usize, robots: &mut [Robot], log: &mut Vec<Progress>, now: u64) {
    let mut outs = Vec::new();
    robots[r].tracker.step(clock(now), &mut |o| outs.push(o));
    let _ = robots[r].tracker.pose(clock(now));
    let _ = robots[r].tracker.wait(clock(now), Duration::from_millis(50));
    check_track(meta, r, &outs);
    let ps: Vec<Progress> = outs
        .iter()
        .filter_map(|o| match o {
            TrackOutput::Progress(p) => Some(*p),
            _ => None,
        })
        .collect();
    log.extend(&ps);
    if log.len() > 4096 {
        log.drain(..2048);
    }
    deliver_progress(robots, &ps, now);
}

fn round(view: &TableView<'_>, robots: &mut [Robot], log: &mut Vec<Progress>, now: u64, version: u64) {
    for (r, robot) in robots.iter_mut().enumerate() {
        step_exec(view, r, robot, now, version);
    }
    for r in 0..robots.len() {
        let inbox = std::mem::take(&mut robots[r].inbox);
        for c in inbox {
            robots[r].tracker.command(c);
        }
        step_tracker(view.meta(), r, robots, log, now);
    }
}
