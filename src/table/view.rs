//! The validated, zero-copy reader: parse a table's layout once, then look
//! entries up in O(1) with every index checked before it is followed.

use std::borrow::Cow;
use std::ops::Range;
use std::path::Path as FsPath;

use super::header::{decode_meta, frame, u16_at, u32_at, u64_at, MAGIC, MAX_META};
use super::meta::{ProblemKind, TableMeta, UnitPlan};
use super::NAV_UNREACHABLE;
use crate::model::cells::RoadmapGeometry;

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
    /// A table set (one table per independent group of robots) where one
    /// table is expected.
    #[error("a table set (one table per independent group of robots), not a single table: `paracord inspect` describes it, `paracord publish` serves it to a fleet")]
    IsTableSet,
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
    /// Robots of one coordinated group stand where their group's plan
    /// never has them.
    #[error("robots {robots} run one plan as a coordinated group, and cells {cells:?} are at no stage boundary of it")]
    OffPlan {
        /// The group's robots, by name.
        robots: String,
        /// Their cells, in that order.
        cells: Vec<u32>,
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

/// An action byte that names no move of the robot from its cell.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BadAction {
    /// Advances a fixed-path robot past its last cell.
    #[error("moves robot {robot} past its goal")]
    PastGoal {
        /// Robot index.
        robot: usize,
    },
    /// A super-robot of a coordinated table has only action 1 (run the
    /// next stage of its plan), and not past the plan's end.
    #[error("has action {action} for super-robot {unit}, past its plan or not 1")]
    PastPlan {
        /// Super-robot index.
        unit: usize,
        /// The action byte.
        action: u8,
    },
    /// A fixed-path robot has only action 1 (advance).
    #[error("has action {action} for robot {robot} on a fixed path")]
    FixedPath {
        /// Robot index.
        robot: usize,
        /// The action byte.
        action: u8,
    },
    /// The roadmap cell has fewer steps than the action names.
    #[error("has action {action} for robot {robot}, whose cell {cell} has {steps} steps")]
    NoSuchStep {
        /// Robot index.
        robot: usize,
        /// The action byte.
        action: u8,
        /// The robot's cell.
        cell: u32,
        /// Steps out of it.
        steps: usize,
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
    /// Per robot, for tables with goal sets (free motion): its goal set, sorted.
    goal_sets: Option<Vec<Vec<u32>>>,
    /// For navigation-function tables: where costs and joint actions lie.
    nav: Option<NavLayout>,
    /// For coordinated tables: the super-robots the entry sections are over.
    units: Option<Units>,
    start: u64,
    goal: u64,
}

/// A coordinated table's super-robots, decoded and checked once.
#[derive(Clone, Debug)]
struct Units {
    plans: Vec<UnitPlan>,
    /// Per robot of the table: its super-robot and its column in that plan.
    of_robot: Vec<(usize, usize)>,
    /// Per super-robot, at every boundary of its plan: the sum of its
    /// robots' cells (strictly increasing, as some robot advances every
    /// stage), to find a boundary from cells by binary search.
    sums: Vec<Vec<u64>>,
}

impl Units {
    /// Reads and checks the "units" section `s` of a fixed-path table's body.
    fn read(meta: &TableMeta, body: &[u8], s: &super::meta::Section) -> Result<Units, TableLoadError> {
        let bad = |s: String| Err(TableLoadError::Inconsistent(s));
        if meta.problem != ProblemKind::FixedPaths {
            return bad("a \"units\" section in a table that is not on fixed paths".into());
        }
        let (plans, used, len): (Vec<UnitPlan>, usize, usize) = decode_section(body, s)?;
        let n = meta.robots.len();
        if used != len || plans.is_empty() || plans.len() > crate::model::scenario::MAX_TABLE_ROBOTS {
            return bad(format!(
                "units section holds {} super-robots in {used} of {} bytes (1 to {} expected)",
                plans.len(),
                len,
                crate::model::scenario::MAX_TABLE_ROBOTS
            ));
        }
        let mut of_robot = vec![None; n];
        let mut sums = Vec::with_capacity(plans.len());
        for (k, u) in plans.iter().enumerate() {
            if u.robots.is_empty() || u.plan.len() < 2 {
                return bad(format!(
                    "super-robot {k} has {} robots and {} stage boundaries",
                    u.robots.len(),
                    u.plan.len()
                ));
            }
            for (col, &r) in u.robots.iter().enumerate() {
                let r = r as usize;
                if r >= n {
                    return bad(format!("super-robot {k} names robot {r} of {n}"));
                }
                if let Some((other, _)) = of_robot[r].replace((k, col)) {
                    return bad(format!(
                        "robot {} is in super-robots {other} and {k}",
                        meta.robots[r].name
                    ));
                }
            }
            let mut sum = Vec::with_capacity(u.plan.len());
            for (b, row) in u.plan.iter().enumerate() {
                if row.len() != u.robots.len() {
                    return bad(format!(
                        "super-robot {k}'s plan has {} cells at boundary {b} for {} robots",
                        row.len(),
                        u.robots.len()
                    ));
                }
                for (col, (&c, &r)) in row.iter().zip(&u.robots).enumerate() {
                    let robot = &meta.robots[r as usize];
                    let expected = match b {
                        0 => Some(0),
                        _ if b + 1 == u.plan.len() => Some(robot.cells - 1),
                        _ => None,
                    };
                    let before = if b > 0 { u.plan[b - 1][col] } else { c };
                    if c >= robot.cells || expected.is_some_and(|e| e != c) || c < before || c > before + 1 {
                        return bad(format!(
                            "super-robot {k}'s plan has robot {} at cell {c} at boundary {b} (cells 0..{}, from cell {before})",
                            robot.name, robot.cells
                        ));
                    }
                }
                let total: u64 = row.iter().map(|&c| c as u64).sum();
                if sum.last().is_some_and(|&last| total <= last) {
                    return bad(format!(
                        "super-robot {k}'s plan halts every robot at boundary {b}"
                    ));
                }
                sum.push(total);
            }
            sums.push(sum);
        }
        let of_robot = match of_robot.iter().position(Option::is_none) {
            Some(r) => return bad(format!("robot {} is in no super-robot", meta.robots[r].name)),
            None => of_robot.into_iter().flatten().collect(),
        };
        Ok(Units {
            plans,
            of_robot,
            sums,
        })
    }
}

/// Where a navigation-function table keeps its per-state arrays, and how
/// its packed joint actions unpack.
#[derive(Clone, Debug)]
struct NavLayout {
    weights: Vec<u32>,
    cost: Range<usize>,
    policy: Range<usize>,
    /// Per robot: the radix of its action, and its place value.
    radix: Vec<u32>,
    place: Vec<u32>,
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

    /// Where the body begins in the table's bytes, and its stored checksum.
    pub(crate) fn body(&self) -> (usize, u32) {
        (self.body_offset, self.body_crc)
    }

    /// Each robot's cell graph, for roadmap tables.
    pub(crate) fn roadmaps(&self) -> Option<&[RoadmapGeometry]> {
        self.roadmaps.as_deref()
    }

    /// The weights a navigation-function table was built for (`None`: a Pareto table).
    pub fn navigation(&self) -> Option<&[u32]> {
        self.nav.as_ref().map(|n| n.weights.as_slice())
    }
}

/// Decodes the small bincode section `s` of a table's `body` (at most
/// [`MAX_META`] bytes, inside the body): the value, the bytes it used and
/// the section's length.
fn decode_section<T: serde::de::DeserializeOwned>(
    body: &[u8],
    s: &super::meta::Section,
) -> Result<(T, usize, usize), TableLoadError> {
    let name = &s.name;
    let range = s
        .offset
        .checked_add(s.len)
        .filter(|e| *e <= body.len() as u64)
        .map(|e| s.offset as usize..e as usize)
        .ok_or_else(|| TableLoadError::Inconsistent(format!("the {name:?} section runs past the body")))?;
    if s.len > MAX_META {
        return Err(TableLoadError::Inconsistent(format!(
            "the {name:?} section holds {} bytes, more than the {MAX_META} a table may hold there",
            s.len
        )));
    }
    let (value, used) = bincode::serde::decode_from_slice(
        &body[range.clone()],
        bincode::config::standard().with_limit::<{ 16 << 20 }>(),
    )
    .map_err(|e| TableLoadError::Inconsistent(format!("{name} section: {e}")))?;
    Ok((value, used, range.len()))
}

fn parse_layout(bytes: &[u8]) -> Result<TableLayout, TableLoadError> {
    let (header, meta_bytes) = frame(bytes, MAGIC)?;
    let meta: TableMeta = decode_meta(meta_bytes)?;
    let body_offset = header.body_offset as usize;
    layout_from_parts(meta, &bytes[body_offset..], body_offset, header.body_crc)
}

fn layout_from_parts(
    meta: TableMeta,
    body: &[u8],
    body_offset: usize,
    body_crc: u32,
) -> Result<TableLayout, TableLoadError> {
    let bad = |s: String| Err(TableLoadError::Inconsistent(s));
    let n = meta.robots.len();
    let units_section = meta.sections.iter().find(|s| s.name == "units");
    // A coordinated table lists a whole component's robots; its entries are
    // over at most MAX_TABLE_ROBOTS super-robots.
    let most = match units_section {
        Some(_) => crate::model::scenario::MAX_ROBOTS,
        None => crate::model::scenario::MAX_TABLE_ROBOTS,
    };
    if n == 0 || n > most {
        return bad(format!("{n} robots"));
    }
    if meta.weights.len() != n {
        return bad(format!("{} weights for {n} robots", meta.weights.len()));
    }
    if let Some(field) = meta.bad_number() {
        return bad(format!("metadata holds {field}"));
    }
    for r in &meta.robots {
        if r.cells < 2 {
            return bad(format!("robot {} has {} cells", r.name, r.cells));
        }
    }
    let units = match units_section {
        Some(s) => Some(Units::read(&meta, body, s)?),
        None => None,
    };
    // Each axis of the joint state: a robot's cells, or a super-robot's boundaries.
    let axis_cells: Vec<u64> = match &units {
        Some(u) => u.plans.iter().map(|p| p.plan.len() as u64).collect(),
        None => meta.robots.iter().map(|r| r.cells as u64).collect(),
    };
    let mut states: u64 = 1;
    for &c in &axis_cells {
        states = states
            .checked_mul(c)
            .filter(|s| *s <= crate::model::scenario::MAX_STATES)
            .ok_or_else(|| TableLoadError::Inconsistent("too many joint states".into()))?;
    }
    if states != meta.states {
        return bad(format!(
            "{} give {states} states, metadata says {}",
            if units.is_some() {
                "the plans' boundaries"
            } else {
                "cell counts"
            },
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
    // Loss and action bytes per entry: one per axis.
    let axes64 = axis_cells.len() as u64;
    let navigation = meta.sections.iter().any(|s| s.name == "navigation");
    if navigation && units.is_some() {
        return bad("a navigation function in a coordinated table".into());
    }
    // Navigation-function tables hold a cost and a joint action per state
    // instead of entry lists; their ranges of the entry sections stay empty.
    let (offsets, losses, next, actions, nav_parts) = if navigation {
        let weights_at = find("navigation", n64 * 4)?;
        let weights: Vec<u32> = (0..n).map(|i| u32_at(body, weights_at.start + 4 * i)).collect();
        for (i, (w, m)) in weights.iter().zip(&meta.weights).enumerate() {
            if *w == 0 || *w as f64 != *m {
                return bad(format!(
                    "navigation function built for weight {w} of robot {i}, but the metadata says {m}"
                ));
            }
        }
        if entries > states || meta.max_entries != (entries > 0) as u32 {
            return bad(format!(
                "a navigation function with {entries} reached states of {states} and up to {} entries at one",
                meta.max_entries
            ));
        }
        let cost = find("cost", states * 4)?;
        let policy = find("policy", states * 2)?;
        (0..0, 0..0, 0..0, 0..0, Some((weights, cost, policy)))
    } else {
        let offsets = find("offsets", (states + 1) * 4)?;
        let losses = find("losses", entries * axes64 * 4)?;
        let next = find("next", entries * 2)?;
        let actions = find("actions", entries * axes64)?;
        let first = u32_at(body, offsets.start) as u64;
        let last = u32_at(body, offsets.end - 4) as u64;
        if first != 0 || last != entries {
            return bad(format!(
                "entry offsets run {first}..{last}, expected 0..{entries}"
            ));
        }
        (offsets, losses, next, actions, None)
    };
    let poses = find("poses", cells_total * 24)?;
    let mut strides = vec![1u64; axis_cells.len()];
    for i in (0..axis_cells.len().saturating_sub(1)).rev() {
        strides[i] = strides[i + 1] * axis_cells[i + 1];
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
            let (graphs, used, len): (Vec<RoadmapGeometry>, usize, usize) = decode_section(body, s)?;
            if used != len || graphs.len() != n {
                return bad(format!(
                    "roadmap section holds {} robots in {used} of {} bytes",
                    graphs.len(),
                    len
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
    let goal_sets = match meta.sections.iter().find(|s| s.name == "goal_sets") {
        None => None,
        Some(s) => {
            let Some(graphs) = &roadmaps else {
                return bad("a \"goal_sets\" section in a table without cell graphs".into());
            };
            let (sets, used, len): (Vec<Vec<u32>>, usize, usize) = decode_section(body, s)?;
            if used != len || sets.len() != n {
                return bad(format!(
                    "goal_sets section holds {} robots in {used} of {} bytes",
                    sets.len(),
                    len
                ));
            }
            for (i, (set, g)) in sets.iter().zip(graphs).enumerate() {
                let sorted = set.windows(2).all(|w| w[0] < w[1]);
                let inside = set.last().is_some_and(|c| *c < meta.robots[i].cells);
                if !sorted || !inside || set.binary_search(&g.goal).is_err() {
                    return bad(format!(
                        "robot {i} ({}): its goal set is not a sorted list of its cells holding its goal cell {}",
                        meta.robots[i].name, g.goal
                    ));
                }
            }
            Some(sets)
        }
    };
    let nav = match nav_parts {
        None => None,
        Some((weights, cost, policy)) => {
            let Some(graphs) = &roadmaps else {
                return bad("a navigation function in a table without cell graphs".into());
            };
            let radix: Vec<u32> = graphs.iter().map(|g| g.action_radix()).collect();
            let joint: u64 = radix.iter().map(|r| *r as u64).product();
            if joint > 1 << 16 {
                return bad(format!(
                    "the robots' actions combine into {joint} joint actions, more than a navigation function packs"
                ));
            }
            let mut place = vec![1u32; n];
            for i in (0..n.saturating_sub(1)).rev() {
                place[i] = place[i + 1] * radix[i + 1];
            }
            Some(NavLayout {
                weights,
                cost,
                policy,
                radix,
                place,
            })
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
        goal_sets,
        nav,
        units,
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
    pub(crate) fn robots(&self) -> usize {
        self.layout.meta.robots.len()
    }

    /// Axes of the joint state, each with one loss and one action byte per
    /// entry: the robots, or a coordinated table's super-robots.
    #[inline]
    fn axes(&self) -> usize {
        self.layout.strides.len()
    }

    /// Boundaries (cells) along axis `axis`.
    #[inline]
    fn axis_len(&self, axis: usize) -> u64 {
        match &self.layout.units {
            Some(u) => u.plans[axis].plan.len() as u64,
            None => self.layout.meta.robots[axis].cells as u64,
        }
    }

    /// Where joint state `state` (in range) stands along axis `axis`.
    #[inline]
    fn axis_at(&self, state: u64, axis: usize) -> u64 {
        (state / self.layout.strides[axis]) % self.axis_len(axis)
    }

    /// For a coordinated table: its super-robots (each robot's plan, by
    /// robot index of this table); `None` for any other table.
    pub fn unit_plans(&self) -> Option<&[UnitPlan]> {
        self.layout.units.as_ref().map(|u| u.plans.as_slice())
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

    /// Each robot's goal set, for tables with goal sets (free motion; each
    /// holds [`TableView::goal_cell`]); `None`: each robot's goal set is its goal cell.
    pub fn goal_sets(&self) -> Option<&[Vec<u32>]> {
        self.layout.goal_sets.as_deref()
    }

    /// Whether `cell` is in robot `robot`'s goal set.
    pub fn in_goal(&self, robot: usize, cell: u32) -> bool {
        match &self.layout.goal_sets {
            Some(sets) => sets[robot].binary_search(&cell).is_ok(),
            None => cell == self.goal_cell(robot),
        }
    }

    /// Whether every robot of joint state `state` is in its goal set.
    pub fn is_goal_state(&self, state: u64) -> bool {
        (0..self.robots()).all(|i| self.in_goal(i, self.cell_of(state, i)))
    }

    /// The goal cell of robot `robot` (with goal sets: the designated cell
    /// of its goal set, where strategies end whenever they can).
    pub fn goal_cell(&self, robot: usize) -> u32 {
        match &self.layout.roadmaps {
            Some(g) => g[robot].goal,
            None => self.layout.meta.robots[robot].cells - 1,
        }
    }

    /// The cell robot `robot` reaches from `cell` with action byte `action`
    /// (0 halts), or why that action does not exist there.
    pub(crate) fn step_target(&self, robot: usize, cell: u32, action: u8) -> Result<u32, BadAction> {
        if action == 0 {
            return Ok(cell);
        }
        match &self.layout.roadmaps {
            None if action == 1 => {
                if cell + 1 >= self.layout.meta.robots[robot].cells {
                    Err(BadAction::PastGoal { robot })
                } else {
                    Ok(cell + 1)
                }
            }
            None => Err(BadAction::FixedPath { robot, action }),
            Some(g) => match g[robot].steps_from(cell).get(action as usize - 1) {
                Some(step) => Ok(step.to),
                None => Err(BadAction::NoSuchStep {
                    robot,
                    action,
                    cell,
                    steps: g[robot].steps_from(cell).len(),
                }),
            },
        }
    }

    /// Index of the joint state with these cells (in a coordinated table,
    /// every group's robots must stand at a boundary of its plan). Allocates
    /// nothing unless it fails.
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
            if self.layout.units.is_none() {
                s += c as u64 * self.layout.strides[i];
            }
        }
        let Some(units) = &self.layout.units else {
            return Ok(s);
        };
        for (k, u) in units.plans.iter().enumerate() {
            let sum: u64 = u.robots.iter().map(|&r| cells[r as usize] as u64).sum();
            let at = units.sums[k].binary_search(&sum).ok().filter(|&b| {
                u.robots
                    .iter()
                    .zip(&u.plan[b])
                    .all(|(&r, &c)| cells[r as usize] == c)
            });
            match at {
                Some(b) => s += b as u64 * self.layout.strides[k],
                None => {
                    return Err(TableLookupError::OffPlan {
                        robots: u
                            .robots
                            .iter()
                            .map(|&r| self.layout.meta.robots[r as usize].name.as_str())
                            .collect::<Vec<_>>()
                            .join(", "),
                        cells: u.robots.iter().map(|&r| cells[r as usize]).collect(),
                    })
                }
            }
        }
        Ok(s)
    }

    /// Cell of robot `robot` in state `state` (state must be in range).
    pub fn cell_of(&self, state: u64, robot: usize) -> u32 {
        match &self.layout.units {
            Some(u) => {
                let (k, col) = u.of_robot[robot];
                u.plans[k].plan[self.axis_at(state, k) as usize][col]
            }
            None => self.axis_at(state, robot) as u32,
        }
    }

    /// What robot `robot` does in global entry `g` of joint state `state`:
    /// whether it moves, and the cell it ends the stage at. In a
    /// coordinated table its super-robot runs a stage of its plan or holds,
    /// and the robot moves when that stage advances it.
    pub(crate) fn robot_step(&self, state: u64, g: u64, robot: usize) -> Result<(bool, u32), BadAction> {
        let cell = self.cell_of(state, robot);
        let Some(units) = &self.layout.units else {
            let action = self.action(g, robot);
            return self.step_target(robot, cell, action).map(|to| (action != 0, to));
        };
        let (k, col) = units.of_robot[robot];
        let plan = &units.plans[k].plan;
        let b = self.axis_at(state, k) as usize;
        match self.action(g, k) {
            0 => Ok((false, cell)),
            1 if b + 1 < plan.len() => Ok((plan[b + 1][col] != cell, plan[b + 1][col])),
            1 => Err(BadAction::PastGoal { robot }),
            action => Err(BadAction::FixedPath { robot, action }),
        }
    }

    /// Writes the cells of `state` into `out` (one per robot).
    pub(crate) fn cells_into(&self, state: u64, out: &mut [u32]) {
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

    /// The global entry indices of M(state), validated against the table
    /// (below the metadata's `entries`; in a navigation-function table the
    /// one entry of a reached state has the state's index).
    pub fn entry_range(&self, state: u64) -> Result<Range<u64>, TableLookupError> {
        self.check_state(state)?;
        if let Some(nav) = &self.layout.nav {
            // One strategy per reached state, its global index the state's.
            let reached = Self::cost_at(self.body, nav, state) != NAV_UNREACHABLE;
            if reached && self.layout.meta.max_entries == 0 {
                return Err(TableLookupError::Corrupt {
                    state,
                    what: "a strategy in a navigation function that says it has none".into(),
                });
            }
            return Ok(state..state + reached as u64);
        }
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

    /// Loss along axis `axis` (a robot, or a coordinated table's
    /// super-robot) in global entry `g` (from [`entry_range`](Self::entry_range)).
    #[inline]
    fn loss(&self, g: u64, axis: usize) -> u32 {
        u32_at(
            self.body,
            self.layout.losses.start + (g as usize * self.axes() + axis) * 4,
        )
    }

    /// Σ βᵢ·Lᵢ of global entry `g` of a Pareto table for `weights` (one
    /// per robot). In a coordinated table each super-robot's loss counts
    /// with the sum of its robots' weights. Allocates nothing.
    #[inline]
    pub(crate) fn weighted_loss(&self, g: u64, weights: &[f64]) -> f64 {
        match &self.layout.units {
            None => crate::model::pareto::weighted((0..self.robots()).map(|i| self.loss(g, i)), weights),
            Some(u) => {
                let mut sum = 0.0;
                for (k, p) in u.plans.iter().enumerate() {
                    let w: f64 = p.robots.iter().map(|&r| weights[r as usize]).sum();
                    sum += self.loss(g, k) as f64 * w;
                }
                sum
            }
        }
    }

    /// The loss vector of global entry `g`. A navigation-function table
    /// stores no loss vectors: its strategy is walked out to the goal (and
    /// checked against the stored costs on the way).
    pub fn entry_losses(&self, g: u64) -> Result<Vec<u32>, TableLookupError> {
        match (&self.layout.nav, &self.layout.units) {
            (Some(_), _) => self.nav_losses(g),
            (None, Some(_)) => self.walked_losses(g),
            (None, None) => Ok((0..self.robots()).map(|i| self.loss(g, i)).collect()),
        }
    }

    /// The loss vector of global entry `g` (see [`entry_losses`](Self::entry_losses);
    /// `u32::MAX` for every robot where a navigation function's walk finds the table corrupt).
    pub fn losses(&self, g: u64) -> Vec<u32> {
        self.entry_losses(g)
            .unwrap_or_else(|_| vec![u32::MAX; self.robots()])
    }

    /// The weights a navigation-function table was built for (`None`: a
    /// Pareto table, whose strategies any weights select among).
    pub fn navigation(&self) -> Option<&[u32]> {
        self.layout.nav.as_ref().map(|n| n.weights.as_slice())
    }

    /// A navigation-function table's cost-to-go Σ βᵢ·Lᵢ at `state` (`None`:
    /// no strategy there, or not a navigation-function table).
    pub fn nav_cost(&self, state: u64) -> Result<Option<u32>, TableLookupError> {
        self.check_state(state)?;
        Ok(self.layout.nav.as_ref().and_then(|nav| {
            let c = Self::cost_at(self.body, nav, state);
            (c != NAV_UNREACHABLE).then_some(c)
        }))
    }

    /// The stored cost of `state` (in range) in a navigation function's body.
    #[inline]
    fn cost_at(body: &[u8], nav: &NavLayout, state: u64) -> u32 {
        u32_at(body, nav.cost.start + state as usize * 4)
    }

    /// Walks a navigation function's strategy from `state` to the goal and
    /// adds up each robot's loss (`time_away`: a stage costs a robot unless
    /// it begins and ends it in its goal set). Every stage must lower the
    /// stored cost by exactly its weighted cost, so a corrupt table cannot
    /// send the walk round in circles for long.
    fn nav_losses(&self, state: u64) -> Result<Vec<u32>, TableLookupError> {
        let n = self.robots();
        let weights = self.navigation().map(|w| w.to_vec()).unwrap_or_default();
        let corrupt = |what: String| TableLookupError::Corrupt { state, what };
        let Some(mut left) = self.nav_cost(state)? else {
            return Err(corrupt("no strategy from here".into()));
        };
        // Cost-free stages (every robot inside its goal set) visit distinct joint goal states.
        let free_limit: u64 = match self.goal_sets() {
            Some(sets) => sets.iter().map(|s| s.len() as u64).product(),
            None => 1,
        };
        let mut losses = vec![0u32; n];
        let (mut s, mut free_run) = (state, 0u64);
        while let Some((s2, _)) = self.follow(s, 0)? {
            let mut paid = 0u64;
            for (i, l) in losses.iter_mut().enumerate() {
                if !(self.in_goal(i, self.cell_of(s, i)) && self.in_goal(i, self.cell_of(s2, i))) {
                    *l += 1;
                    paid += weights[i] as u64;
                }
            }
            let next = self.nav_cost(s2)?.unwrap_or(NAV_UNREACHABLE);
            if next as u64 + paid != left as u64 {
                return Err(corrupt(format!(
                    "the navigation function steps from cost {left} to {next} at a stage costing {paid}"
                )));
            }
            free_run = if paid == 0 { free_run + 1 } else { 0 };
            if free_run > free_limit {
                return Err(corrupt(
                    "the navigation function goes round in circles inside the goal sets".into(),
                ));
            }
            (s, left) = (s2, next);
        }
        Ok(losses)
    }

    /// A coordinated table's loss vector of global entry `g`, per robot:
    /// its strategy walked to the goal, each robot's loss the stages until
    /// it stands at its goal for good.
    fn walked_losses(&self, g: u64) -> Result<Vec<u32>, TableLookupError> {
        // The state owning entry g: the first whose entries end past it.
        let states = self.layout.meta.states;
        let end_of = |s: u64| u32_at(self.body, self.layout.offsets.start + (s as usize + 1) * 4) as u64;
        let (mut lo, mut hi) = (0u64, states);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if end_of(mid) > g {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        let state = lo;
        let start = self.entry_range(state)?.start;
        let n = self.robots();
        let mut losses = vec![0u32; n];
        let (mut s, mut e, mut stage) = (state, g - start, 0u32);
        // Every stage runs some super-robot one boundary on: a walk is no
        // longer than their plans.
        let most: u64 = (0..self.axes()).map(|k| self.axis_len(k)).sum();
        loop {
            for (r, l) in losses.iter_mut().enumerate() {
                if self.cell_of(s, r) != self.goal_cell(r) {
                    *l = stage + 1;
                }
            }
            match self.follow(s, e)? {
                None => return Ok(losses),
                Some(_) if stage as u64 > most => {
                    return Err(TableLookupError::Corrupt {
                        state,
                        what: format!("entry {} runs past the end of every plan", g - start),
                    })
                }
                Some((s2, e2)) => (s, e, stage) = (s2, e2, stage + 1),
            }
        }
    }

    /// Action byte along axis `axis` (a robot, or a coordinated table's
    /// super-robot) in global entry `g`: 0 halt, k > 0 the k-th move (fixed
    /// paths: 1 = advance; see [`step_target`](Self::step_target)).
    #[inline]
    fn action(&self, g: u64, robot: usize) -> u8 {
        if let Some(nav) = &self.layout.nav {
            let packed = u16_at(self.body, nav.policy.start + g as usize * 2) as u32;
            // Cannot exceed 255: the radix is one more than a cell's step count (a u8).
            return ((packed / nav.place[robot]) % nav.radix[robot]) as u8;
        }
        self.body[self.layout.actions.start + g as usize * self.axes() + robot]
    }

    /// Raw continuation index of global entry `g` ([`super::NO_NEXT`] at the goal).
    #[inline]
    pub(crate) fn next_raw(&self, g: u64) -> u16 {
        if let Some(nav) = &self.layout.nav {
            // Every robot halting ends the strategy; any move continues it at the successor's one entry.
            let packed = u16_at(self.body, nav.policy.start + g as usize * 2);
            return if packed == 0 { super::NO_NEXT } else { 0 };
        }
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
        for i in 0..self.axes() {
            let a = self.action(g, i);
            if a == 0 {
                continue;
            }
            let c = self.axis_at(state, i) as u32;
            let to = match &self.layout.units {
                None => self.step_target(i, c, a),
                Some(_) if a == 1 && (c as u64) + 1 < self.axis_len(i) => Ok(c + 1),
                Some(_) => Err(BadAction::PastPlan { unit: i, action: a }),
            }
            .map_err(|what| TableLookupError::Corrupt {
                state,
                what: format!("entry {entry} {what}"),
            })?;
            // Cells of one robot are below its cell count, so this stays inside the table.
            succ = succ - c as u64 * self.layout.strides[i] + to as u64 * self.layout.strides[i];
            moves = true;
        }
        if !moves {
            if next != super::NO_NEXT || !(state == self.goal_state() || self.is_goal_state(state)) {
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
    pub(crate) fn from_bytes(bytes: Vec<u8>) -> Result<TableBuf, TableLoadError> {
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
    pub(crate) fn view(&self) -> TableView<'_> {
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
}
