//! The table: the product of the offline build and the one thing executors
//! read (DESIGN.md §4).
//!
//! One flat, position-independent byte layout serves on disk, in an iceoryx2
//! shared-memory sample and in memory:
//!
//! ```text
//! 0   header, 64 bytes, little-endian:
//!       magic "PARACORD" | format version u32 | header length u32 (64)
//!       metadata length u64 | body offset u64 | body length u64
//!       metadata CRC-32 u32 | body CRC-32 u32 | 12 reserved bytes | header CRC-32 u32
//! 64  metadata: bincode (serde, standard config) of [`TableMeta`]
//!     padding to a multiple of 8
//!     body: named sections at 8-aligned offsets given in the metadata
//!       "offsets"  u32 × (states + 1)  entries of state s are offsets[s]..offsets[s+1]
//!       "losses"   u32 × entries × N   loss vector of each entry, in stages
//!       "next"     u16 × entries       index of the continuing entry in the successor
//!       "actions"  u8  × entries × N   per-robot action: 0 halt, k > 0 the k-th move
//!       "poses"    f64 × 3 × Σ cells   [x, y, theta] of every robot's every cell
//!       "roadmap"  (roadmap tables only) bincode of one
//!                  [`RoadmapGeometry`] per robot: its cell graph, start and goal
//! ```
//!
//! State index is lexicographic over the robots' cells, robot 0 most
//! significant. Fixed-path tables have one move per robot (1 = advance one
//! cell; start = every robot at cell 0, goal = every robot at its last cell).
//! Roadmap tables add the "roadmap" section: action k > 0 moves a robot along
//! the k-th step out of its cell, and start and goal cells are recorded per
//! robot. The section is small (it grows with cells, not joint states) and is
//! decoded and checked once when the layout is parsed.
//!
//! [`TableView::parse`] checks the header, the metadata and every section's
//! bounds in time independent of the table's size; every offset and
//! next-index is checked again when a lookup follows it. The body checksum is
//! verified by [`TableView::verify_body`] (done when loading a file).

use std::borrow::Cow;
use std::io::{Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::Path as FsPath;

use serde::{Deserialize, Serialize};

use crate::roadmap::cells::RoadmapGeometry;
use crate::scenario::CollisionModel;
use crate::solver::{Solution, NO_NEXT};

/// First eight bytes of every table.
pub const MAGIC: [u8; 8] = *b"PARACORD";
/// The format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;
/// Bytes of the fixed header.
pub const HEADER_LEN: usize = 64;
/// Largest metadata block accepted (guards allocation from a hostile length).
const MAX_META: u64 = 16 << 20;

/// Which problem class a table solves (DESIGN.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ProblemKind {
    /// Robots on fixed paths (paper §III).
    FixedPaths,
    /// Robots on independent roadmaps (paper §IV); the body has a "roadmap" section.
    Roadmaps,
}

/// Which loss each robot counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LossKind {
    /// A stage costs a robot unless it is at its goal and stays (the paper's).
    TimeAway,
    /// A robot's loss is the stage of its final arrival (multi-agent path finding's sum of costs).
    Arrival,
}

impl LossKind {
    /// The scenario-file name of this convention.
    pub fn as_str(self) -> &'static str {
        match self {
            LossKind::TimeAway => "time_away",
            LossKind::Arrival => "arrival",
        }
    }
}

/// What the table says about one robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotMeta {
    /// Name from the scenario.
    pub name: String,
    /// Number of cells (goal cell + 1).
    pub cells: u32,
    /// Metres per second.
    pub speed: f64,
    /// Body, for trackers and run reports.
    pub shape: ShapeMeta,
    /// Waypoints `[x, y, theta]` of the fixed path (empty for a robot on a
    /// roadmap: its cell graph is in the "roadmap" section).
    pub path: Vec<[f64; 3]>,
}

/// A robot body as recorded in a table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ShapeMeta {
    /// Disc of this radius.
    Disc(f64),
    /// Convex polygon, counter-clockwise vertices in the robot frame.
    Polygon(Vec<[f64; 2]>),
}

impl ShapeMeta {
    /// The body as a geometry shape, or why the recorded shape is unusable.
    pub fn shape(&self) -> Result<crate::geometry::Shape, String> {
        match self {
            ShapeMeta::Disc(r) if r.is_finite() && *r > 0.0 => Ok(crate::geometry::Shape::disc(*r)),
            ShapeMeta::Disc(r) => Err(format!("disc radius {r}")),
            ShapeMeta::Polygon(v) => crate::geometry::Shape::convex_polygon(v),
        }
    }
}

/// Where one named section of the body lies, relative to the body's start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Section {
    /// Section name.
    pub name: String,
    /// Byte offset from the body's start.
    pub offset: u64,
    /// Length in bytes.
    pub len: u64,
}

/// The self-description of a table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableMeta {
    /// Scenario name.
    pub scenario: String,
    /// Hash of the scenario it was built from.
    pub scenario_hash: u64,
    /// Problem class.
    pub problem: ProblemKind,
    /// Collision model the table is valid for.
    pub collision_model: CollisionModel,
    /// Loss convention.
    pub loss: LossKind,
    /// Seconds per stage.
    pub dt: f64,
    /// The robots, in scenario order.
    pub robots: Vec<RobotMeta>,
    /// Default priorities from the scenario.
    pub weights: Vec<f64>,
    /// Joint states (product of cell counts).
    pub states: u64,
    /// States whose robots are clear of each other.
    pub valid_states: u64,
    /// Entries (minimal strategies summed over states).
    pub entries: u64,
    /// Largest number of entries at one state.
    pub max_entries: u32,
    /// Pairwise collision checks made by the build.
    pub collision_checks: u64,
    /// Wall-clock seconds the build took.
    pub build_seconds: f64,
    /// Program and version that built it.
    pub built_by: String,
    /// The body's sections.
    pub sections: Vec<Section>,
}

/// Why bytes are not a usable table.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum TableLoadError {
    /// Shorter than what the header promises.
    #[error("truncated: {len} bytes, but the header needs {need}")]
    Truncated {
        /// Bytes present.
        len: u64,
        /// Bytes required.
        need: u64,
    },
    /// Not a paracord table at all.
    #[error("not a paracord table (magic bytes {found:?})")]
    BadMagic {
        /// The first bytes found.
        found: Vec<u8>,
    },
    /// Written by another format version.
    #[error("table format version {found}, but this paracord reads version {supported}")]
    UnsupportedVersion {
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// A checksum does not match: the bytes were changed after writing.
    #[error(
        "{part} checksum mismatch (stored {stored:#010x}, computed {computed:#010x}): the table is corrupted"
    )]
    Checksum {
        /// Which part: header, metadata or body.
        part: &'static str,
        /// Stored value.
        stored: u32,
        /// Computed value.
        computed: u32,
    },
    /// Bytes after the end of the body.
    #[error("{extra} unexpected bytes after the end of the table")]
    TrailingBytes {
        /// How many.
        extra: u64,
    },
    /// The header or metadata contradicts itself.
    #[error("inconsistent table: {0}")]
    Inconsistent(String),
}

/// Why a table file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum TableFileError {
    /// The file could not be read.
    #[error("{file}: cannot read the table: {error}")]
    Read {
        /// File name.
        file: String,
        /// I/O error.
        error: std::io::Error,
    },
    /// The bytes are not a valid table.
    #[error("{file}: {error}")]
    Invalid {
        /// File name.
        file: String,
        /// What is wrong.
        error: TableLoadError,
    },
}

/// Why a lookup in a table failed: a bad query, or corruption found when
/// following an index.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum TableLookupError {
    /// The joint state has the wrong number of cells.
    #[error("a joint state of this table has {expected} cells, got {got}")]
    WrongArity {
        /// Robots in the table.
        expected: usize,
        /// Cells given.
        got: usize,
    },
    /// A cell index beyond the robot's path.
    #[error("robot {robot} ({name}) has cells 0..={last}, got {cell}")]
    CellOutOfRange {
        /// Robot index.
        robot: usize,
        /// Robot name.
        name: String,
        /// Its last cell.
        last: u32,
        /// The cell asked for.
        cell: u32,
    },
    /// A state index beyond the table.
    #[error("state {state} is outside the table ({states} states)")]
    StateOutOfRange {
        /// Index asked for.
        state: u64,
        /// States in the table.
        states: u64,
    },
    /// An entry index beyond the state's list.
    #[error("state {state} has {count} entries, asked for entry {entry}")]
    EntryOutOfRange {
        /// State.
        state: u64,
        /// Entry asked for.
        entry: u64,
        /// Entries present.
        count: u64,
    },
    /// The table's indices do not hold together.
    #[error("corrupted table at state {state}: {what}")]
    Corrupt {
        /// Where.
        state: u64,
        /// What.
        what: String,
    },
}

/// Everything learnt from a table's header and metadata: owned, so it can
/// live beside the bytes it describes (a file buffer or a shared-memory
/// sample) and hand out views of them without allocating.
#[derive(Clone, Debug)]
pub struct TableLayout {
    meta: TableMeta,
    total_len: usize,
    body_offset: usize,
    body_crc: u32,
    strides: Vec<u64>,
    offsets: Range<usize>,
    losses: Range<usize>,
    next: Range<usize>,
    actions: Range<usize>,
    poses: Range<usize>,
    pose_base: Vec<usize>,
    /// Per robot, for roadmap tables: its cell graph.
    roadmaps: Option<Vec<RoadmapGeometry>>,
    start: u64,
    goal: u64,
}

/// A validated, zero-copy view of table bytes for lookups.
#[derive(Clone, Debug)]
pub struct TableView<'a> {
    layout: Cow<'a, TableLayout>,
    body: &'a [u8],
}

impl TableLayout {
    /// Checks the header, metadata and section bounds of `bytes`, in time
    /// independent of the table's size (the body is not read).
    pub fn parse(bytes: &[u8]) -> Result<TableLayout, TableLoadError> {
        parse_layout(bytes)
    }

    /// A view of `bytes`, which must be the bytes this layout was parsed from
    /// (or a copy of them). Allocates nothing.
    pub fn view<'a>(&'a self, bytes: &'a [u8]) -> Result<TableView<'a>, TableLoadError> {
        if bytes.len() != self.total_len {
            return Err(TableLoadError::Inconsistent(format!(
                "{} bytes given for a table of {} bytes",
                bytes.len(),
                self.total_len
            )));
        }
        Ok(TableView {
            layout: Cow::Borrowed(self),
            body: &bytes[self.body_offset..],
        })
    }

    /// The table's self-description.
    pub fn meta(&self) -> &TableMeta {
        &self.meta
    }

    /// Each robot's cell graph, for roadmap tables.
    pub fn roadmaps(&self) -> Option<&[RoadmapGeometry]> {
        self.roadmaps.as_deref()
    }

    /// Total length in bytes.
    pub fn len(&self) -> usize {
        self.total_len
    }

    /// Never true: a table has at least its header.
    pub fn is_empty(&self) -> bool {
        false
    }
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    let mut w = [0u8; 4];
    w.copy_from_slice(&b[at..at + 4]);
    u32::from_le_bytes(w)
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(w)
}

fn pad8(x: u64) -> u64 {
    x.div_ceil(8) * 8
}

fn parse_layout(bytes: &[u8]) -> Result<TableLayout, TableLoadError> {
    let len = bytes.len() as u64;
    if bytes.len() < 8 || bytes[..8] != MAGIC {
        return Err(TableLoadError::BadMagic {
            found: bytes[..bytes.len().min(8)].to_vec(),
        });
    }
    if bytes.len() < HEADER_LEN {
        return Err(TableLoadError::Truncated {
            len,
            need: HEADER_LEN as u64,
        });
    }
    let version = u32_at(bytes, 8);
    if version != FORMAT_VERSION {
        return Err(TableLoadError::UnsupportedVersion {
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let stored = u32_at(bytes, 60);
    let computed = crc32fast::hash(&bytes[..60]);
    if stored != computed {
        return Err(TableLoadError::Checksum {
            part: "header",
            stored,
            computed,
        });
    }
    let header_len = u32_at(bytes, 12) as u64;
    let meta_len = u64_at(bytes, 16);
    let body_offset = u64_at(bytes, 24);
    let body_len = u64_at(bytes, 32);
    let meta_crc = u32_at(bytes, 40);
    let body_crc = u32_at(bytes, 44);
    if header_len != HEADER_LEN as u64 {
        return Err(TableLoadError::Inconsistent(format!(
            "header length {header_len}, expected {HEADER_LEN}"
        )));
    }
    if meta_len > MAX_META {
        return Err(TableLoadError::Inconsistent(format!(
            "metadata of {meta_len} bytes is implausibly large"
        )));
    }
    if body_offset != pad8(HEADER_LEN as u64 + meta_len) {
        return Err(TableLoadError::Inconsistent(format!(
            "body offset {body_offset} does not follow {meta_len} bytes of metadata"
        )));
    }
    let need = body_offset
        .checked_add(body_len)
        .ok_or_else(|| TableLoadError::Inconsistent(format!("body length {body_len} overflows")))?;
    if len < need {
        return Err(TableLoadError::Truncated { len, need });
    }
    if len > need {
        return Err(TableLoadError::TrailingBytes { extra: len - need });
    }
    let meta_bytes = &bytes[HEADER_LEN..HEADER_LEN + meta_len as usize];
    let computed = crc32fast::hash(meta_bytes);
    if computed != meta_crc {
        return Err(TableLoadError::Checksum {
            part: "metadata",
            stored: meta_crc,
            computed,
        });
    }
    let config = bincode::config::standard().with_limit::<{ 16 << 20 }>();
    let (meta, used): (TableMeta, usize) = bincode::serde::decode_from_slice(meta_bytes, config)
        .map_err(|e| TableLoadError::Inconsistent(format!("metadata does not decode: {e}")))?;
    if used as u64 != meta_len {
        return Err(TableLoadError::Inconsistent(format!(
            "metadata decodes from {used} of its {meta_len} bytes"
        )));
    }
    let body = &bytes[body_offset as usize..];
    layout_from_parts(meta, body, body_offset as usize, body_crc)
}

fn layout_from_parts(
    meta: TableMeta,
    body: &[u8],
    body_offset: usize,
    body_crc: u32,
) -> Result<TableLayout, TableLoadError> {
    let bad = |s: String| Err(TableLoadError::Inconsistent(s));
    let n = meta.robots.len();
    if n == 0 || n > crate::scenario::MAX_ROBOTS {
        return bad(format!("{n} robots"));
    }
    if meta.weights.len() != n {
        return bad(format!("{} weights for {n} robots", meta.weights.len()));
    }
    let mut states: u64 = 1;
    for r in &meta.robots {
        if r.cells < 2 {
            return bad(format!("robot {} has {} cells", r.name, r.cells));
        }
        states = states
            .checked_mul(r.cells as u64)
            .filter(|s| *s <= crate::scenario::MAX_STATES)
            .ok_or_else(|| TableLoadError::Inconsistent("too many joint states".into()))?;
    }
    if states != meta.states {
        return bad(format!(
            "cell counts give {states} states, metadata says {}",
            meta.states
        ));
    }
    let entries = meta.entries;
    if entries >= u32::MAX as u64 {
        return bad(format!("{entries} entries"));
    }
    let cells_total: u64 = meta.robots.iter().map(|r| r.cells as u64).sum();
    let find = |name: &str, want: u64| -> Result<Range<usize>, TableLoadError> {
        let s = meta
            .sections
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| TableLoadError::Inconsistent(format!("no {name:?} section")))?;
        if s.len != want {
            return Err(TableLoadError::Inconsistent(format!(
                "section {name:?} has {} bytes, expected {want}",
                s.len
            )));
        }
        let end = s
            .offset
            .checked_add(s.len)
            .filter(|e| *e <= body.len() as u64)
            .ok_or_else(|| {
                TableLoadError::Inconsistent(format!(
                    "section {name:?} ({} bytes at {}) runs past the body ({} bytes)",
                    s.len,
                    s.offset,
                    body.len()
                ))
            })?;
        Ok(s.offset as usize..end as usize)
    };
    let n64 = n as u64;
    let offsets = find("offsets", (states + 1) * 4)?;
    let losses = find("losses", entries * n64 * 4)?;
    let next = find("next", entries * 2)?;
    let actions = find("actions", entries * n64)?;
    let poses = find("poses", cells_total * 24)?;
    let first = u32_at(body, offsets.start) as u64;
    let last = u32_at(body, offsets.end - 4) as u64;
    if first != 0 || last != entries {
        return bad(format!(
            "entry offsets run {first}..{last}, expected 0..{entries}"
        ));
    }
    let mut strides = vec![1u64; n];
    for i in (0..n.saturating_sub(1)).rev() {
        strides[i] = strides[i + 1] * meta.robots[i + 1].cells as u64;
    }
    let mut pose_base = Vec::with_capacity(n);
    let mut acc = 0usize;
    for r in &meta.robots {
        pose_base.push(acc);
        acc += r.cells as usize;
    }
    let (roadmaps, start, goal) = match meta.problem {
        ProblemKind::FixedPaths => (None, 0, states - 1),
        ProblemKind::Roadmaps => {
            let s = meta
                .sections
                .iter()
                .find(|s| s.name == "roadmap")
                .ok_or_else(|| {
                    TableLoadError::Inconsistent("roadmap table without a \"roadmap\" section".into())
                })?;
            let range = s
                .offset
                .checked_add(s.len)
                .filter(|e| *e <= body.len() as u64 && s.len <= MAX_META)
                .map(|e| s.offset as usize..e as usize)
                .ok_or_else(|| {
                    TableLoadError::Inconsistent("the \"roadmap\" section runs past the body".into())
                })?;
            let (graphs, used): (Vec<RoadmapGeometry>, usize) = bincode::serde::decode_from_slice(
                &body[range.clone()],
                bincode::config::standard().with_limit::<{ 16 << 20 }>(),
            )
            .map_err(|e| TableLoadError::Inconsistent(format!("roadmap section: {e}")))?;
            if used != range.len() || graphs.len() != n {
                return bad(format!(
                    "roadmap section holds {} robots in {used} of {} bytes",
                    graphs.len(),
                    range.len()
                ));
            }
            let (mut start, mut goal) = (0u64, 0u64);
            for (i, (g, r)) in graphs.iter().zip(&meta.robots).enumerate() {
                g.check(r.cells)
                    .map_err(|e| TableLoadError::Inconsistent(format!("robot {} ({}): {e}", i, r.name)))?;
                start += g.start as u64 * strides[i];
                goal += g.goal as u64 * strides[i];
            }
            (Some(graphs), start, goal)
        }
    };
    Ok(TableLayout {
        meta,
        total_len: body_offset + body.len(),
        body_offset,
        body_crc,
        strides,
        offsets,
        losses,
        next,
        actions,
        poses,
        pose_base,
        roadmaps,
        start,
        goal,
    })
}

impl<'a> TableView<'a> {
    /// Checks the header, metadata and section bounds of `bytes` and returns a
    /// view for lookups. Does not read the body. (Executors that keep a view
    /// per stage hold a [`TableLayout`] instead and call [`TableLayout::view`].)
    pub fn parse(bytes: &'a [u8]) -> Result<TableView<'a>, TableLoadError> {
        let layout = parse_layout(bytes)?;
        Ok(TableView {
            body: &bytes[layout.body_offset..],
            layout: Cow::Owned(layout),
        })
    }

    /// Recomputes the body checksum: proof that no byte changed since the build.
    pub fn verify_body(&self) -> Result<(), TableLoadError> {
        let computed = crc32fast::hash(self.body);
        if computed != self.layout.body_crc {
            return Err(TableLoadError::Checksum {
                part: "body",
                stored: self.layout.body_crc,
                computed,
            });
        }
        Ok(())
    }

    /// The table's self-description.
    pub fn meta(&self) -> &TableMeta {
        &self.layout.meta
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.layout.meta.robots.len()
    }

    /// Number of joint states.
    pub fn states(&self) -> u64 {
        self.layout.meta.states
    }

    /// The start state (fixed paths: every robot at cell 0).
    pub fn start_state(&self) -> u64 {
        self.layout.start
    }

    /// The goal state (fixed paths: every robot at its last cell).
    pub fn goal_state(&self) -> u64 {
        self.layout.goal
    }

    /// Each robot's cell graph, for roadmap tables.
    pub fn roadmaps(&self) -> Option<&[RoadmapGeometry]> {
        self.layout.roadmaps.as_deref()
    }

    /// The goal cell of robot `robot`.
    pub fn goal_cell(&self, robot: usize) -> u32 {
        match &self.layout.roadmaps {
            Some(g) => g[robot].goal,
            None => self.layout.meta.robots[robot].cells - 1,
        }
    }

    /// The cell robot `robot` reaches from `cell` with action byte `action`
    /// (0 halts), or why that action does not exist there.
    pub fn step_target(&self, robot: usize, cell: u32, action: u8) -> Result<u32, String> {
        if action == 0 {
            return Ok(cell);
        }
        match &self.layout.roadmaps {
            None if action == 1 => {
                if cell + 1 >= self.layout.meta.robots[robot].cells {
                    Err(format!("moves robot {robot} past its goal"))
                } else {
                    Ok(cell + 1)
                }
            }
            None => Err(format!("has action {action} for robot {robot} on a fixed path")),
            Some(g) => match g[robot].steps_from(cell).get(action as usize - 1) {
                Some(step) => Ok(step.to),
                None => Err(format!(
                    "has action {action} for robot {robot}, whose cell {cell} has {} steps",
                    g[robot].steps_from(cell).len()
                )),
            },
        }
    }

    /// Index of the joint state with these cells.
    pub fn state_index(&self, cells: &[u32]) -> Result<u64, TableLookupError> {
        if cells.len() != self.robots() {
            return Err(TableLookupError::WrongArity {
                expected: self.robots(),
                got: cells.len(),
            });
        }
        let mut s = 0u64;
        for (i, (&c, r)) in cells.iter().zip(&self.layout.meta.robots).enumerate() {
            if c >= r.cells {
                return Err(TableLookupError::CellOutOfRange {
                    robot: i,
                    name: r.name.clone(),
                    last: r.cells - 1,
                    cell: c,
                });
            }
            s += c as u64 * self.layout.strides[i];
        }
        Ok(s)
    }

    /// Cell of robot `robot` in state `state` (state must be in range).
    pub fn cell_of(&self, state: u64, robot: usize) -> u32 {
        ((state / self.layout.strides[robot]) % self.layout.meta.robots[robot].cells as u64) as u32
    }

    /// Writes the cells of `state` into `out` (one per robot).
    pub fn cells_into(&self, state: u64, out: &mut [u32]) {
        for (i, c) in out.iter_mut().enumerate().take(self.robots()) {
            *c = self.cell_of(state, i);
        }
    }

    /// The cells of `state`.
    pub fn cells(&self, state: u64) -> Vec<u32> {
        let mut v = vec![0; self.robots()];
        self.cells_into(state, &mut v);
        v
    }

    fn check_state(&self, state: u64) -> Result<(), TableLookupError> {
        if state >= self.layout.meta.states {
            return Err(TableLookupError::StateOutOfRange {
                state,
                states: self.layout.meta.states,
            });
        }
        Ok(())
    }

    /// The global entry indices of M(state), validated against the table.
    pub fn entry_range(&self, state: u64) -> Result<Range<u64>, TableLookupError> {
        self.check_state(state)?;
        let at = self.layout.offsets.start + state as usize * 4;
        let a = u32_at(self.body, at) as u64;
        let b = u32_at(self.body, at + 4) as u64;
        if a > b || b > self.layout.meta.entries || b - a > self.layout.meta.max_entries as u64 {
            return Err(TableLookupError::Corrupt {
                state,
                what: format!(
                    "entry range {a}..{b} (table has {} entries)",
                    self.layout.meta.entries
                ),
            });
        }
        Ok(a..b)
    }

    /// Number of minimal strategies from `state` (0 when the state is in collision
    /// or no plan reaches the goal from it).
    pub fn entry_count(&self, state: u64) -> Result<u64, TableLookupError> {
        self.entry_range(state).map(|r| r.end - r.start)
    }

    /// Global index of entry `entry` of M(state).
    pub fn entry_index(&self, state: u64, entry: u64) -> Result<u64, TableLookupError> {
        let r = self.entry_range(state)?;
        if entry >= r.end - r.start {
            return Err(TableLookupError::EntryOutOfRange {
                state,
                entry,
                count: r.end - r.start,
            });
        }
        Ok(r.start + entry)
    }

    /// Loss of robot `robot` in global entry `g` (from [`entry_range`](Self::entry_range)).
    #[inline]
    pub fn loss(&self, g: u64, robot: usize) -> u32 {
        u32_at(
            self.body,
            self.layout.losses.start + (g as usize * self.robots() + robot) * 4,
        )
    }

    /// Writes the loss vector of global entry `g` into `out`.
    pub fn losses_into(&self, g: u64, out: &mut [u32]) {
        for (i, l) in out.iter_mut().enumerate().take(self.robots()) {
            *l = self.loss(g, i);
        }
    }

    /// The loss vector of global entry `g`.
    pub fn losses(&self, g: u64) -> Vec<u32> {
        let mut v = vec![0; self.robots()];
        self.losses_into(g, &mut v);
        v
    }

    /// Action byte of robot `robot` in global entry `g`: 0 halt, k > 0 the
    /// k-th move (fixed paths: 1 = advance; see [`step_target`](Self::step_target)).
    #[inline]
    pub fn action(&self, g: u64, robot: usize) -> u8 {
        self.body[self.layout.actions.start + g as usize * self.robots() + robot]
    }

    /// Raw continuation index of global entry `g` ([`NO_NEXT`] at the goal).
    #[inline]
    pub fn next_raw(&self, g: u64) -> u16 {
        let at = self.layout.next.start + g as usize * 2;
        u16::from_le_bytes([self.body[at], self.body[at + 1]])
    }

    /// Follows entry `entry` of M(state): the successor state and the entry of
    /// its list that continues the strategy, or `None` at the goal. Every
    /// index is checked before it is used.
    pub fn follow(&self, state: u64, entry: u64) -> Result<Option<(u64, u64)>, TableLookupError> {
        let g = self.entry_index(state, entry)?;
        let next = self.next_raw(g);
        let mut succ = state;
        let mut moves = false;
        for i in 0..self.robots() {
            let a = self.action(g, i);
            if a == 0 {
                continue;
            }
            let c = self.cell_of(state, i);
            let to = self
                .step_target(i, c, a)
                .map_err(|what| TableLookupError::Corrupt {
                    state,
                    what: format!("entry {entry} {what}"),
                })?;
            // Cells of one robot are below its cell count, so this stays inside the table.
            succ = succ - c as u64 * self.layout.strides[i] + to as u64 * self.layout.strides[i];
            moves = true;
        }
        if !moves {
            if next != NO_NEXT || state != self.goal_state() {
                return Err(TableLookupError::Corrupt {
                    state,
                    what: format!("entry {entry} halts every robot away from the goal"),
                });
            }
            return Ok(None);
        }
        let count = self.entry_count(succ)?;
        if next as u64 >= count {
            return Err(TableLookupError::Corrupt {
                state,
                what: format!("entry {entry} continues at entry {next} of state {succ}, which has {count}"),
            });
        }
        Ok(Some((succ, next as u64)))
    }

    /// `[x, y, theta]` of robot `robot` at cell `cell` (both must be in range).
    pub fn pose(&self, robot: usize, cell: u32) -> [f64; 3] {
        let at = self.layout.poses.start + (self.layout.pose_base[robot] + cell as usize) * 24;
        let f = |k: usize| f64::from_bits(u64_at(self.body, at + 8 * k));
        [f(0), f(1), f(2)]
    }
}

/// Table bytes loaded from a file and verified, owning their buffer.
#[derive(Clone, Debug)]
pub struct TableBuf {
    bytes: Vec<u8>,
    layout: TableLayout,
}

impl TableBuf {
    /// Verifies `bytes` (header, metadata, sections and body checksum).
    pub fn from_bytes(bytes: Vec<u8>) -> Result<TableBuf, TableLoadError> {
        let layout = TableLayout::parse(&bytes)?;
        layout.view(&bytes)?.verify_body()?;
        Ok(TableBuf { bytes, layout })
    }

    /// Reads and verifies a table file.
    pub fn load(file: &FsPath) -> Result<TableBuf, TableFileError> {
        let label = file.display().to_string();
        let bytes = std::fs::read(file).map_err(|error| TableFileError::Read {
            file: label.clone(),
            error,
        })?;
        TableBuf::from_bytes(bytes).map_err(|error| TableFileError::Invalid { file: label, error })
    }

    /// A view for lookups (cheap: the bytes were verified when loaded).
    pub fn view(&self) -> TableView<'_> {
        TableView {
            layout: Cow::Borrowed(&self.layout),
            body: &self.bytes[self.layout.body_offset..],
        }
    }

    /// The parsed header and metadata.
    pub fn layout(&self) -> &TableLayout {
        &self.layout
    }

    /// The raw bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// Gives the raw bytes back.
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
}

/// What the writer needs besides the solution: the self-description (its
/// `sections`, `states`, `entries` are filled in by the writer) and the pose
/// of every robot's every cell.
pub struct TableParts<'s> {
    /// Self-description.
    pub meta: TableMeta,
    /// The DP's arrays.
    pub solution: &'s Solution,
    /// Per robot, `[x, y, theta]` of each cell.
    pub poses: Vec<Vec<[f64; 3]>>,
    /// Per robot, for roadmap tables: its cell graph.
    pub roadmaps: Option<Vec<RoadmapGeometry>>,
}

trait ToLe {
    fn put_le<W: Write>(&self, w: &mut CrcWriter<W>) -> std::io::Result<()>;
}

impl ToLe for u32 {
    fn put_le<W: Write>(&self, w: &mut CrcWriter<W>) -> std::io::Result<()> {
        w.put(&self.to_le_bytes())
    }
}

impl ToLe for u16 {
    fn put_le<W: Write>(&self, w: &mut CrcWriter<W>) -> std::io::Result<()> {
        w.put(&self.to_le_bytes())
    }
}

struct CrcWriter<W: Write> {
    inner: W,
    crc: crc32fast::Hasher,
    buf: Vec<u8>,
}

impl<W: Write> CrcWriter<W> {
    fn put(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        if bytes.len() >= 1 << 15 {
            self.flush_buf()?;
            self.crc.update(bytes);
            return self.inner.write_all(bytes);
        }
        self.buf.extend_from_slice(bytes);
        if self.buf.len() >= 1 << 16 {
            self.flush_buf()?;
        }
        Ok(())
    }
    /// Writes numbers as little-endian bytes: straight from memory on
    /// little-endian machines, converted one by one elsewhere.
    fn put_all<T: bytemuck::Pod + ToLe>(&mut self, xs: &[T]) -> std::io::Result<()> {
        if cfg!(target_endian = "little") {
            for chunk in xs.chunks(1 << 14) {
                self.put(bytemuck::cast_slice(chunk))?;
            }
        } else {
            for x in xs {
                x.put_le(self)?;
            }
        }
        Ok(())
    }
    fn flush_buf(&mut self) -> std::io::Result<()> {
        self.crc.update(&self.buf);
        self.inner.write_all(&self.buf)?;
        self.buf.clear();
        Ok(())
    }
    fn pad_to(&mut self, written: &mut u64, to: u64) -> std::io::Result<()> {
        while *written < to {
            self.put(&[0])?;
            *written += 1;
        }
        Ok(())
    }
}

/// Writes a table to `out`; returns its length in bytes.
pub fn write<W: Write + Seek>(mut out: W, parts: TableParts<'_>) -> std::io::Result<u64> {
    let sol = parts.solution;
    let n = sol.robots as u64;
    let entries = sol.entries();
    let states = sol.offsets.len() as u64 - 1;
    let cells_total: u64 = parts.poses.iter().map(|p| p.len() as u64).sum();
    let mut meta = parts.meta;
    meta.states = states;
    meta.entries = entries;
    meta.valid_states = sol.valid_states;
    meta.max_entries = sol.max_entries;
    let roadmap_bytes = match &parts.roadmaps {
        Some(g) => bincode::serde::encode_to_vec(g, bincode::config::standard())
            .map_err(|e| std::io::Error::other(format!("cannot encode the roadmap section: {e}")))?,
        None => Vec::new(),
    };
    let mut at = 0u64;
    let mut sections = Vec::new();
    let mut list = vec![
        ("offsets", (states + 1) * 4),
        ("losses", entries * n * 4),
        ("next", entries * 2),
        ("actions", entries * n),
        ("poses", cells_total * 24),
    ];
    if parts.roadmaps.is_some() {
        list.push(("roadmap", roadmap_bytes.len() as u64));
    }
    for (name, len) in list {
        sections.push(Section {
            name: name.into(),
            offset: at,
            len,
        });
        at = pad8(at + len);
    }
    let body_len = sections.last().map(|s| s.offset + s.len).unwrap_or(0);
    meta.sections = sections.clone();
    let meta_bytes = bincode::serde::encode_to_vec(&meta, bincode::config::standard())
        .map_err(|e| std::io::Error::other(format!("cannot encode table metadata: {e}")))?;
    let body_offset = pad8(HEADER_LEN as u64 + meta_bytes.len() as u64);

    let start = out.stream_position()?;
    out.write_all(&[0u8; HEADER_LEN])?;
    out.write_all(&meta_bytes)?;
    out.write_all(&vec![
        0u8;
        (body_offset - HEADER_LEN as u64 - meta_bytes.len() as u64)
            as usize
    ])?;

    let mut w = CrcWriter {
        inner: &mut out,
        crc: crc32fast::Hasher::new(),
        buf: Vec::with_capacity(1 << 17),
    };
    let mut written = 0u64;
    w.put_all(&sol.offsets)?;
    written += sections[0].len;
    w.pad_to(&mut written, sections[1].offset)?;
    w.put_all(&sol.losses)?;
    written += sections[1].len;
    w.pad_to(&mut written, sections[2].offset)?;
    w.put_all(&sol.next)?;
    written += sections[2].len;
    w.pad_to(&mut written, sections[3].offset)?;
    w.put(&sol.actions)?;
    written += sections[3].len;
    w.pad_to(&mut written, sections[4].offset)?;
    for robot in &parts.poses {
        for p in robot {
            for v in p {
                w.put(&v.to_bits().to_le_bytes())?;
            }
        }
    }
    written += sections[4].len;
    if let Some(s) = sections.get(5) {
        w.pad_to(&mut written, s.offset)?;
        w.put(&roadmap_bytes)?;
    }
    w.flush_buf()?;
    let body_crc = w.crc.finalize();

    let mut header = [0u8; HEADER_LEN];
    header[..8].copy_from_slice(&MAGIC);
    header[8..12].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    header[12..16].copy_from_slice(&(HEADER_LEN as u32).to_le_bytes());
    header[16..24].copy_from_slice(&(meta_bytes.len() as u64).to_le_bytes());
    header[24..32].copy_from_slice(&body_offset.to_le_bytes());
    header[32..40].copy_from_slice(&body_len.to_le_bytes());
    header[40..44].copy_from_slice(&crc32fast::hash(&meta_bytes).to_le_bytes());
    header[44..48].copy_from_slice(&body_crc.to_le_bytes());
    let hcrc = crc32fast::hash(&header[..60]);
    header[60..64].copy_from_slice(&hcrc.to_le_bytes());
    out.seek(SeekFrom::Start(start))?;
    out.write_all(&header)?;
    out.seek(SeekFrom::Start(start + body_offset + body_len))?;
    out.flush()?;
    Ok(body_offset + body_len)
}

/// Writes a table into memory.
pub fn to_bytes(parts: TableParts<'_>) -> Vec<u8> {
    let mut cur = std::io::Cursor::new(Vec::new());
    // Writing into a Vec cannot fail except on metadata encoding, which cannot fail for these types.
    let _ = write(&mut cur, parts);
    cur.into_inner()
}

/// Writes a table file atomically (a temporary file renamed into place), so a
/// failed or interrupted build never leaves a partial table behind.
pub fn write_file(path: &FsPath, parts: TableParts<'_>) -> std::io::Result<u64> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = std::path::PathBuf::from(tmp);
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut bw = std::io::BufWriter::with_capacity(1 << 20, file);
        let len = write(&mut bw, parts)?;
        let file = bw.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)?;
        Ok(len)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
