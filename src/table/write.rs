//! The writer: a solution's arrays and the self-description, out as one
//! table (to any `Write + Seek`, into memory, or atomically to a file).

use std::io::{Seek, SeekFrom, Write};
use std::path::Path as FsPath;

use super::header::{pad8, Header, HEADER_LEN, MAX_META};
use super::meta::{Section, TableMeta, UnitPlan};
use crate::model::cells::RoadmapGeometry;

/// The solved arrays a table stores, as plain slices (the solvers produce
/// them; the table does not depend on their types).
#[derive(Clone, Copy, Debug)]
pub struct TableArrays<'s> {
    /// Number of robots N.
    pub robots: usize,
    /// States + 1 entry offsets: state s owns entries `offsets[s]..offsets[s+1]`.
    pub offsets: &'s [u32],
    /// N losses per entry.
    pub losses: &'s [u32],
    /// Continuation index per entry ([`super::NO_NEXT`] at the goal).
    pub next: &'s [u16],
    /// N action bytes per entry.
    pub actions: &'s [u8],
    /// States whose robots are clear of each other.
    pub valid_states: u64,
    /// Largest number of minimal strategies at one state.
    pub max_entries: u32,
}

/// The arrays of a navigation-function table (docs/design.md, "The
/// navigation function"): per joint state one cost and one packed joint action.
#[derive(Clone, Copy, Debug)]
pub struct NavArrays<'s> {
    /// The whole weights it was built for, one per robot.
    pub weights: &'s [u32],
    /// Per joint state: Σ βᵢ·Lᵢ of its best strategy (`u32::MAX`: none).
    pub cost: &'s [u32],
    /// Per joint state: the packed joint action (see [`crate::model::cells::RoadmapGeometry::action_radix`]).
    pub policy: &'s [u16],
    /// States whose robots are clear of each other.
    pub valid_states: u64,
    /// States with a strategy.
    pub reached: u64,
}

/// What a table holds per joint state.
#[derive(Clone, Copy, Debug)]
pub enum TableBody<'s> {
    /// The complete sets of minimal strategies (the Pareto table).
    Strategies(TableArrays<'s>),
    /// One weighted cost-to-go and joint action (roadmap and free-motion tables only).
    Navigation(NavArrays<'s>),
}

/// What the writer needs: the self-description (its `sections`, `states`,
/// `entries` are filled in by the writer), the solved arrays and the pose of
/// every robot's every cell.
pub struct TableParts<'s> {
    /// Self-description.
    pub meta: TableMeta,
    /// The solved arrays.
    pub arrays: TableBody<'s>,
    /// Per robot, `[x, y, theta]` of each cell.
    pub poses: Vec<Vec<[f64; 3]>>,
    /// Per robot, for roadmap tables: its cell graph.
    pub roadmaps: Option<Vec<RoadmapGeometry>>,
    /// Per robot, for roadmap tables with goal sets (free motion): its goal
    /// set, sorted (written as the "goal_sets" section).
    pub goal_sets: Option<Vec<Vec<u32>>>,
    /// For a coordinated table: its super-robots (the "units" section; the
    /// arrays' robots are then these super-robots).
    pub units: Option<Vec<UnitPlan>>,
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

/// One section's contents, as the writer puts them out.
enum Payload<'a> {
    U32(&'a [u32]),
    U16(&'a [u16]),
    Bytes(&'a [u8]),
    Poses(&'a [Vec<[f64; 3]>]),
}

impl Payload<'_> {
    fn len(&self) -> u64 {
        match self {
            Payload::U32(x) => x.len() as u64 * 4,
            Payload::U16(x) => x.len() as u64 * 2,
            Payload::Bytes(x) => x.len() as u64,
            Payload::Poses(p) => p.iter().map(|r| r.len() as u64).sum::<u64>() * 24,
        }
    }

    fn put<W: Write>(&self, w: &mut CrcWriter<W>) -> std::io::Result<()> {
        match self {
            Payload::U32(x) => w.put_all(x),
            Payload::U16(x) => w.put_all(x),
            Payload::Bytes(x) => w.put(x),
            Payload::Poses(robots) => {
                for robot in robots.iter() {
                    for p in robot {
                        for v in p {
                            w.put(&v.to_bits().to_le_bytes())?;
                        }
                    }
                }
                Ok(())
            }
        }
    }
}

/// Writes a table to `out`; returns its length in bytes.
pub fn write<W: Write + Seek>(mut out: W, parts: TableParts<'_>) -> std::io::Result<u64> {
    let cells_total: u64 = parts.poses.iter().map(|p| p.len() as u64).sum();
    let mut meta = parts.meta;
    let roadmap_bytes = match &parts.roadmaps {
        Some(g) => bincode::serde::encode_to_vec(g, bincode::config::standard())
            .map_err(|e| std::io::Error::other(format!("cannot encode the roadmap section: {e}")))?,
        None => Vec::new(),
    };
    // Readers refuse these sections beyond MAX_META: never write one.
    if roadmap_bytes.len() as u64 > MAX_META {
        return Err(std::io::Error::other(format!(
            "the roadmap section would hold {} bytes (the robots' cell graphs, {} cells in all); a table holds at most {MAX_META}",
            roadmap_bytes.len(),
            cells_total
        )));
    }
    let goal_bytes = match (&parts.roadmaps, &parts.goal_sets) {
        (Some(_), Some(g)) => Some(
            bincode::serde::encode_to_vec(g, bincode::config::standard())
                .map_err(|e| std::io::Error::other(format!("cannot encode the goal_sets section: {e}")))?,
        ),
        _ => None,
    };
    let units_bytes = match &parts.units {
        Some(u) => Some(
            bincode::serde::encode_to_vec(u, bincode::config::standard())
                .map_err(|e| std::io::Error::other(format!("cannot encode the units section: {e}")))?,
        ),
        None => None,
    };
    if units_bytes.as_ref().is_some_and(|b| b.len() as u64 > MAX_META) {
        return Err(std::io::Error::other(format!(
            "the units section (the coordinated groups' plans) would hold more than the {MAX_META} bytes a table holds there"
        )));
    }
    let mut list: Vec<(&str, Payload<'_>)> = match parts.arrays {
        TableBody::Strategies(sol) => {
            meta.states = sol.offsets.len() as u64 - 1;
            meta.entries = sol.next.len() as u64;
            meta.valid_states = sol.valid_states;
            meta.max_entries = sol.max_entries;
            vec![
                ("offsets", Payload::U32(sol.offsets)),
                ("losses", Payload::U32(sol.losses)),
                ("next", Payload::U16(sol.next)),
                ("actions", Payload::Bytes(sol.actions)),
            ]
        }
        TableBody::Navigation(nav) => {
            if parts.roadmaps.is_none() {
                return Err(std::io::Error::other(
                    "a navigation function needs the robots' cell graphs (roadmap and free-motion tables only)",
                ));
            }
            meta.states = nav.cost.len() as u64;
            meta.entries = nav.reached;
            meta.valid_states = nav.valid_states;
            meta.max_entries = (nav.reached > 0) as u32;
            vec![
                ("navigation", Payload::U32(nav.weights)),
                ("cost", Payload::U32(nav.cost)),
                ("policy", Payload::U16(nav.policy)),
            ]
        }
    };
    list.push(("poses", Payload::Poses(&parts.poses)));
    if parts.roadmaps.is_some() {
        list.push(("roadmap", Payload::Bytes(&roadmap_bytes)));
    }
    if let Some(g) = &goal_bytes {
        list.push(("goal_sets", Payload::Bytes(g)));
    }
    if let Some(u) = &units_bytes {
        list.push(("units", Payload::Bytes(u)));
    }
    let mut at = 0u64;
    let mut sections = Vec::new();
    for (name, payload) in &list {
        sections.push(Section {
            name: (*name).into(),
            offset: at,
            len: payload.len(),
        });
        at = pad8(at + payload.len());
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
    for (section, (_, payload)) in sections.iter().zip(&list) {
        w.pad_to(&mut written, section.offset)?;
        payload.put(&mut w)?;
        written += section.len;
    }
    w.flush_buf()?;
    let body_crc = w.crc.finalize();

    let header = Header::new(
        meta_bytes.len() as u64,
        body_len,
        crc32fast::hash(&meta_bytes),
        body_crc,
    )
    .encode();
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
    write_atomically(path, |out| write(out, parts))
}

/// Writes `bytes` (a table set) to a file atomically, as [`write_file`] does.
pub fn write_bytes_file(path: &FsPath, bytes: &[u8]) -> std::io::Result<u64> {
    write_atomically(path, |out| {
        out.write_all(bytes)?;
        Ok(bytes.len() as u64)
    })
}

/// Writes a file through `write` into a temporary file renamed into place
/// once synced, so a failure or an interruption never leaves a partial file
/// behind. Returns what `write` returned (the bytes written).
fn write_atomically(
    path: &FsPath,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<u64>,
) -> std::io::Result<u64> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = std::path::PathBuf::from(tmp);
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut bw = std::io::BufWriter::with_capacity(1 << 20, file);
        let len = write(&mut bw)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::cells::RoadmapGeometry;
    use crate::model::scenario::{CollisionModel, LossConvention};
    use crate::table::{ProblemKind, RobotMeta, ShapeMeta};

    #[test]
    fn a_roadmap_section_larger_than_readers_accept_is_not_written() {
        let meta = TableMeta {
            scenario: "big".into(),
            scenario_hash: 0,
            problem: ProblemKind::Roadmaps,
            collision_model: CollisionModel::Synchronous,
            loss: LossConvention::TimeAway,
            dt: 1.0,
            robots: vec![RobotMeta {
                name: "r0".into(),
                cells: 2,
                speed: 1.0,
                shape: ShapeMeta::Disc(0.1),
                path: Vec::new(),
            }],
            weights: vec![1.0],
            states: 2,
            valid_states: 2,
            entries: 0,
            max_entries: 0,
            collision_checks: 0,
            build_seconds: 0.0,
            built_by: String::new(),
            sections: Vec::new(),
        };
        // One node name longer than the section may be.
        let graph = RoadmapGeometry {
            nodes: vec!["n".repeat(MAX_META as usize + 1)],
            node_at: vec![[0.0, 0.0]],
            edges: Vec::new(),
            start: 0,
            goal: 1,
            step_offsets: vec![0, 0, 0],
            steps: Vec::new(),
        };
        let parts = TableParts {
            meta,
            arrays: TableBody::Strategies(TableArrays {
                robots: 1,
                offsets: &[0, 0, 0],
                losses: &[],
                next: &[],
                actions: &[],
                valid_states: 2,
                max_entries: 0,
            }),
            poses: vec![vec![[0.0; 3]; 2]],
            roadmaps: Some(vec![graph]),
            goal_sets: None,
            units: None,
        };
        let err = write(std::io::Cursor::new(Vec::new()), parts).expect_err("refused");
        assert!(err.to_string().contains("roadmap section would hold"), "{err}");
    }
}
