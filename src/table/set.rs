//! Table sets: one table per independent group of robots, stored and
//! published as one (docs/design.md, "Independent groups").
//!
//! A fleet whose robots fall into groups that never meet is as many
//! independent problems (found by the build, `build::groups`). A table set holds each
//! group's table whole, so everything that reads a table reads a group's
//! unchanged, and the executor of a robot decides from its own group's
//! table alone:
//!
//! ```text
//! 0   header, 64 bytes, the table header's layout with magic "PARACSET":
//!       magic | format version u32 | header length u32 (64)
//!       metadata length u64 | body offset u64 | body length u64
//!       metadata CRC-32 u32 | body CRC-32 u32 (0: unused) | 12 reserved | header CRC-32 u32
//! 64  metadata: bincode of [`SetMeta`]: the scenario, its hash, every robot's
//!     name in scenario order, and per group its robots (scenario indices,
//!     ascending) and where its table lies in the body
//!     padding to a multiple of 8
//!     body: the groups' tables, each a complete table (its own header,
//!           metadata and checksums) at an 8-aligned offset, in group order
//! ```
//!
//! The set's body has no checksum of its own: each group's table carries
//! its header, metadata and body checksums, and nothing outside the tables
//! is read. A group's table lists its robots in scenario order and carries
//! the scenario's hash.
//!
//! [`FleetLayout`] reads either form: a single table is a fleet of one group.

use std::ops::Range;
use std::path::Path as FsPath;

use serde::{Deserialize, Serialize};

use super::header::{decode_meta, frame, pad8, Header, HEADER_LEN, SET_MAGIC};
use super::meta::TableMeta;
use super::view::{TableFileError, TableLayout, TableLoadError, TableView};
use crate::model::scenario::MAX_ROBOTS;

/// The self-description of a table set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetMeta {
    /// Scenario name.
    pub scenario: String,
    /// Hash of the scenario it was built from (every group's table carries it).
    pub scenario_hash: u64,
    /// Every robot's name, in scenario order.
    pub robots: Vec<String>,
    /// The groups, ordered by their first robot.
    pub groups: Vec<SetGroup>,
    /// Program and version that built it.
    pub built_by: String,
}

/// One group of a table set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetGroup {
    /// Its robots, as scenario indices, ascending.
    pub robots: Vec<u32>,
    /// Byte offset of its table from the body's start (a multiple of 8).
    pub offset: u64,
    /// Length of its table in bytes.
    pub len: u64,
}

/// One group's table inside a fleet's bytes.
#[derive(Clone, Debug)]
pub struct GroupLayout {
    /// The group's robots, as scenario indices, ascending.
    pub robots: Vec<usize>,
    /// Where its table lies in the fleet's bytes.
    pub range: Range<usize>,
    /// Its table, parsed.
    pub layout: TableLayout,
}

/// The parsed layout of a fleet's tables: one table (a fleet of one group)
/// or a table set. Parsing reads the headers and metadata only, in time
/// independent of the tables' sizes.
#[derive(Clone, Debug)]
pub struct FleetLayout {
    set: Option<SetMeta>,
    groups: Vec<GroupLayout>,
}

impl FleetLayout {
    /// Parses a table or a table set.
    pub fn parse(bytes: &[u8]) -> Result<FleetLayout, TableLoadError> {
        if bytes.len() < 8 || bytes[..8] != SET_MAGIC {
            let layout = TableLayout::parse(bytes)?;
            let robots = (0..layout.meta().robots.len()).collect();
            return Ok(FleetLayout {
                set: None,
                groups: vec![GroupLayout {
                    robots,
                    range: 0..bytes.len(),
                    layout,
                }],
            });
        }
        let (header, meta_bytes) = frame(bytes, SET_MAGIC)?;
        let meta: SetMeta = decode_meta(meta_bytes)?;
        let groups = check_set(&meta, bytes, header.body_offset as usize)?;
        Ok(FleetLayout {
            set: Some(meta),
            groups,
        })
    }

    /// Whether these are a table set (else one table).
    pub fn is_set(&self) -> bool {
        self.set.is_some()
    }

    /// The groups, ordered by their first robot (one for a single table).
    pub fn groups(&self) -> &[GroupLayout] {
        &self.groups
    }

    /// The group holding the robot named `robot`.
    pub fn group_of(&self, robot: &str) -> Option<usize> {
        self.groups
            .iter()
            .position(|g| g.layout.meta().robots.iter().any(|r| r.name == robot))
    }

    /// Every robot's name, in scenario order.
    pub fn robot_names(&self) -> Vec<&str> {
        match &self.set {
            Some(m) => m.robots.iter().map(String::as_str).collect(),
            None => self.groups[0]
                .layout
                .meta()
                .robots
                .iter()
                .map(|r| r.name.as_str())
                .collect(),
        }
    }

    /// Scenario name.
    pub fn scenario(&self) -> &str {
        &self.groups[0].layout.meta().scenario
    }

    /// Hash of the scenario.
    pub fn scenario_hash(&self) -> u64 {
        self.groups[0].layout.meta().scenario_hash
    }

    /// The bytes of group `k`'s table within the fleet's `bytes`.
    pub fn table_bytes<'a>(&self, bytes: &'a [u8], k: usize) -> &'a [u8] {
        &bytes[self.groups[k].range.clone()]
    }

    /// A lookup view of group `k`'s table within the fleet's `bytes`.
    pub fn view<'a>(&'a self, bytes: &'a [u8], k: usize) -> Result<TableView<'a>, TableLoadError> {
        self.groups[k].layout.view(self.table_bytes(bytes, k))
    }

    /// Verifies every group's body checksum.
    pub fn verify(&self, bytes: &[u8]) -> Result<(), TableLoadError> {
        for k in 0..self.groups.len() {
            self.view(bytes, k)?.verify_body()?;
        }
        Ok(())
    }

    /// A description of the whole fleet for run reports and traces: the
    /// first group's metadata with every group's robots and default weights
    /// in scenario order, and counts summed over the groups. For a single
    /// table, its metadata. It describes no one table (its `sections` are
    /// empty for a set).
    pub fn fleet_meta(&self) -> TableMeta {
        let first = self.groups[0].layout.meta();
        if self.set.is_none() {
            return first.clone();
        }
        let n: usize = self.groups.iter().map(|g| g.robots.len()).sum();
        let mut robots = vec![None; n];
        let mut weights = vec![1.0; n];
        for g in &self.groups {
            let m = g.layout.meta();
            for (local, &r) in g.robots.iter().enumerate() {
                robots[r] = Some(m.robots[local].clone());
                weights[r] = m.weights[local];
            }
        }
        let metas = || self.groups.iter().map(|g| g.layout.meta());
        TableMeta {
            robots: robots.into_iter().flatten().collect(),
            weights,
            states: metas().map(|m| m.states).sum(),
            valid_states: metas().map(|m| m.valid_states).sum(),
            entries: metas().map(|m| m.entries).sum(),
            max_entries: metas().map(|m| m.max_entries).max().unwrap_or(0),
            collision_checks: metas().map(|m| m.collision_checks).sum(),
            build_seconds: metas().map(|m| m.build_seconds).sum(),
            sections: Vec::new(),
            ..first.clone()
        }
    }
}

/// Checks a set's groups against its metadata and its bytes: the groups
/// partition the robots, their tables lie in the body in order without
/// overlapping, each parses, names its group's robots in order and carries
/// the set's scenario, and all share one problem, collision model, loss and dt.
fn check_set(meta: &SetMeta, bytes: &[u8], body_offset: usize) -> Result<Vec<GroupLayout>, TableLoadError> {
    let bad = |s: String| Err(TableLoadError::Inconsistent(s));
    let n = meta.robots.len();
    if n == 0 || n > MAX_ROBOTS {
        return bad(format!("a table set of {n} robots"));
    }
    if meta.groups.is_empty() {
        return bad("a table set of no groups".into());
    }
    let body_len = (bytes.len() - body_offset) as u64;
    let mut owner = vec![None; n];
    let mut end = 0u64;
    let mut groups = Vec::with_capacity(meta.groups.len());
    for (k, g) in meta.groups.iter().enumerate() {
        if g.robots.is_empty() {
            return bad(format!("group {k} has no robots"));
        }
        for (i, &r) in g.robots.iter().enumerate() {
            let r = r as usize;
            if r >= n {
                return bad(format!("group {k} names robot {r} of {n}"));
            }
            if i > 0 && g.robots[i - 1] as usize >= r {
                return bad(format!("group {k}'s robots are not ascending"));
            }
            if let Some(other) = owner[r].replace(k) {
                return bad(format!("robot {} is in groups {other} and {k}", meta.robots[r]));
            }
        }
        if g.offset % 8 != 0 || g.offset < end {
            return bad(format!(
                "group {k}'s table at body offset {} (the previous one ends at {end})",
                g.offset
            ));
        }
        end = match g.offset.checked_add(g.len) {
            Some(e) if e <= body_len => e,
            _ => {
                return bad(format!(
                    "group {k}'s table ({} bytes at offset {}) runs past the body's {body_len} bytes",
                    g.len, g.offset
                ))
            }
        };
        let range = body_offset + g.offset as usize..body_offset + end as usize;
        let layout = TableLayout::parse(&bytes[range.clone()])
            .map_err(|e| TableLoadError::Inconsistent(format!("group {k}'s table: {e}")))?;
        let m = layout.meta();
        let names: Vec<&str> = m.robots.iter().map(|r| r.name.as_str()).collect();
        let expected: Vec<&str> = g
            .robots
            .iter()
            .map(|&r| meta.robots[r as usize].as_str())
            .collect();
        if names != expected {
            return bad(format!(
                "group {k}'s table has robots {names:?}, the set lists {expected:?}"
            ));
        }
        if m.scenario_hash != meta.scenario_hash {
            return bad(format!(
                "group {k}'s table has scenario hash {:016x}, the set {:016x}",
                m.scenario_hash, meta.scenario_hash
            ));
        }
        if let Some(first) = groups.first().map(|g: &GroupLayout| g.layout.meta()) {
            if (first.problem, first.collision_model, first.loss, first.dt)
                != (m.problem, m.collision_model, m.loss, m.dt)
            {
                return bad(format!(
                    "group {k}'s table differs from group 0's in its problem, collision model, loss or dt"
                ));
            }
        }
        groups.push(GroupLayout {
            robots: g.robots.iter().map(|&r| r as usize).collect(),
            range,
            layout,
        });
    }
    if let Some(r) = owner.iter().position(Option::is_none) {
        return bad(format!("robot {} is in no group", meta.robots[r]));
    }
    Ok(groups)
}

/// A fleet's tables (one table or a table set) loaded from a file and
/// verified (every checksum of every group's table), owning their bytes.
#[derive(Clone, Debug)]
pub struct FleetBuf {
    bytes: Vec<u8>,
    layout: FleetLayout,
}

impl FleetBuf {
    /// Verifies `bytes`.
    pub(crate) fn from_bytes(bytes: Vec<u8>) -> Result<FleetBuf, TableLoadError> {
        let layout = FleetLayout::parse(&bytes)?;
        layout.verify(&bytes)?;
        Ok(FleetBuf { bytes, layout })
    }

    /// Reads and verifies a table or table set file.
    pub fn load(file: &FsPath) -> Result<FleetBuf, TableFileError> {
        let label = file.display().to_string();
        let bytes = std::fs::read(file).map_err(|error| TableFileError::Read {
            file: label.clone(),
            error,
        })?;
        FleetBuf::from_bytes(bytes).map_err(|error| TableFileError::Invalid { file: label, error })
    }

    /// The parsed layout.
    pub fn layout(&self) -> &FleetLayout {
        &self.layout
    }

    /// The raw bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }
}

/// Serialises a table set: the scenario's name, hash and robot names, and
/// per group its robots (scenario indices, ascending) and its table's bytes
/// (as [`super::to_bytes`] wrote them).
pub fn set_to_bytes(
    scenario: &str,
    scenario_hash: u64,
    robots: &[String],
    groups: &[(Vec<usize>, Vec<u8>)],
) -> Vec<u8> {
    let mut offset = 0u64;
    let mut listed = Vec::with_capacity(groups.len());
    for (robots, table) in groups {
        listed.push(SetGroup {
            robots: robots.iter().map(|&r| r as u32).collect(),
            offset,
            len: table.len() as u64,
        });
        offset = pad8(offset + table.len() as u64);
    }
    let meta = SetMeta {
        scenario: scenario.to_string(),
        scenario_hash,
        robots: robots.to_vec(),
        groups: listed,
        built_by: format!("paracord {}", env!("CARGO_PKG_VERSION")),
    };
    // Encoding these plain types into a Vec cannot fail.
    let meta_bytes = bincode::serde::encode_to_vec(&meta, bincode::config::standard()).unwrap_or_default();
    let header = Header::new(meta_bytes.len() as u64, offset, crc32fast::hash(&meta_bytes), 0);
    let mut out = Vec::with_capacity(header.body_offset as usize + offset as usize);
    out.extend_from_slice(&header.encode_as(SET_MAGIC));
    out.extend_from_slice(&meta_bytes);
    out.resize(header.body_offset as usize, 0);
    for (_, table) in groups {
        out.extend_from_slice(table);
        out.resize(pad8(out.len() as u64) as usize, 0);
    }
    debug_assert_eq!(
        out.len(),
        HEADER_LEN.max(header.body_offset as usize) + offset as usize
    );
    out
}
