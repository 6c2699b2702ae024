//! The movingai multi-agent path finding benchmark format
//! (<https://movingai.com/benchmarks/formats.html>): a `.map` grid and a
//! `.scen` list of agents, turned into a roadmap [`ScenarioFile`] or a
//! free-motion one.
//!
//! Conventions:
//! - Terrain `.`, `G` (ground) and `S` (swamp) are passable; `@`, `O` (out of
//!   bounds), `T` (trees) and `W` (water) are blocked, as in the MAPF benchmarks.
//! - `x` is the column and `y` the row, row 0 being the first map row.
//! - The grid becomes one shared roadmap [`ROADMAP`]: a node `"x,y"` per
//!   passable cell at `[x, -y]` (so row 0 is at the top of plots, not upside
//!   down), and a straight unit edge between 4-connected passable neighbours.
//! - Robots are discs of radius [`RADIUS`] at speed 1 with `dt` 1, so a stage
//!   moves one cell. Two such discs on adjacent cells are 1 apart, and a
//!   right-angle "following" move stays `sqrt(0.5)` > 0.6 apart: only same-cell
//!   and head-on swap moves collide, the usual MAPF vertex and edge conflicts.
//! - The loss is [`LossConvention::Arrival`] (MAPF's sum of costs).
//! - [`to_free_scenario`] describes the same problem in free motion: the
//!   cells not on the roadmap become obstacles of a workspace spanning the
//!   map (their unit squares, one rectangle per horizontal run), and each
//!   robot a free-motion disc on a `grid4` lattice of spacing 1 anchored at
//!   its start cell's centre, so its cells are the roadmap's nodes and its
//!   steps the roadmap's edges.

use std::collections::{BTreeMap, VecDeque};

use crate::model::scenario::{
    CollisionModel, DiscFile, EdgeFile, GoalFile, GoalRegionFile, LatticeKind, LossConvention, RoadmapFile,
    RoadmapRef, RobotFile, ScenarioFile, ShapeFile, StartFile, WorkspaceFile, MAX_STATES, MAX_TABLE_ROBOTS,
};

/// Terrain characters treated as passable.
pub(crate) const PASSABLE: &[u8] = b".GS";
/// Terrain characters treated as blocked.
pub(crate) const BLOCKED: &[u8] = b"@OTW";
/// Name of the shared roadmap of imported scenarios.
pub const ROADMAP: &str = "grid";
/// Disc radius of imported robots, in cells.
pub const RADIUS: f64 = 0.3;
/// Radius of the goal disc of robots imported as free-motion robots
/// ([`to_free_scenario`]): it holds only the goal cell's lattice point.
pub const GOAL_RADIUS: f64 = 0.1;

/// Why a movingai file could not be imported. Displays as `FILE: line N: ...`
/// (or `FILE: ...` for what concerns the whole file).
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// A problem on one line of a file.
    #[error("{file}: line {line}: {message}")]
    Line {
        /// File label as given.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong, naming the value.
        message: String,
    },
    /// A problem with a file as a whole.
    #[error("{file}: {message}")]
    File {
        /// File label as given.
        file: String,
        /// What is wrong.
        message: String,
    },
}

/// A parsed `.map` grid.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GridMap {
    label: String,
    width: usize,
    height: usize,
    /// Terrain characters, row-major: `terrain[y * width + x]`.
    terrain: Vec<u8>,
}

impl GridMap {
    /// The label the map was parsed under.
    #[cfg(test)]
    fn label(&self) -> &str {
        &self.label
    }

    /// Number of columns.
    pub(crate) fn width(&self) -> usize {
        self.width
    }

    /// Number of rows.
    pub(crate) fn height(&self) -> usize {
        self.height
    }

    /// The terrain character at column `x`, row `y`, or `None` outside the map.
    pub(crate) fn terrain(&self, x: usize, y: usize) -> Option<u8> {
        if x < self.width && y < self.height {
            self.terrain.get(y * self.width + x).copied()
        } else {
            None
        }
    }

    /// Whether the cell at column `x`, row `y` is inside the map and passable.
    pub(crate) fn passable(&self, x: usize, y: usize) -> bool {
        self.terrain(x, y).is_some_and(|c| PASSABLE.contains(&c))
    }

    /// Number of passable cells.
    #[cfg(test)]
    fn passable_count(&self) -> usize {
        self.terrain.iter().filter(|c| PASSABLE.contains(c)).count()
    }
}

/// One agent line of a `.scen` file.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenEntry {
    /// Label of the `.scen` file it came from.
    pub file: String,
    /// Its 1-based line number there.
    pub line: usize,
    /// Bucket (the benchmark's difficulty group).
    pub bucket: u64,
    /// Map file name as written.
    pub map: String,
    /// Map width the scenario was made for.
    pub map_width: usize,
    /// Map height the scenario was made for.
    pub map_height: usize,
    /// Start `[x, y]` (column, row).
    pub start: [usize; 2],
    /// Goal `[x, y]` (column, row).
    pub goal: [usize; 2],
    /// Optimal single-agent path length as written.
    pub optimal_length: f64,
}

/// Options of [`to_scenario`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImportOptions {
    /// Keep only the connected components holding the agents' starts (default
    /// true): cells no agent can reach only enlarge the state space.
    pub prune: bool,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions { prune: true }
    }
}

/// The roadmap node name of cell `(x, y)`: `"x,y"`.
pub(crate) fn node_name(x: usize, y: usize) -> String {
    format!("{x},{y}")
}

/// Lines of `text`, numbered from 1, without a byte-order mark or `\r`.
fn numbered(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
}

/// Parses a `.map` file; `label` names it in errors.
pub fn parse_map(label: &str, text: &str) -> Result<GridMap, ImportError> {
    let err = |line: usize, message: String| ImportError::Line {
        file: label.to_string(),
        line,
        message,
    };
    let total = numbered(text).count();
    let mut lines = numbered(text);
    // (value, line) of `type`, `height`, `width`.
    let mut header: [Option<(usize, usize)>; 3] = [None; 3];
    let names = ["type", "height", "width"];
    let map_line = loop {
        let Some((n, line)) = lines.next() else {
            return Err(err(
                total + 1,
                "the file ends before the `map` line (a map starts `type octile`, `height H`, `width W`, `map`)"
                    .into(),
            ));
        };
        let words: Vec<&str> = line.split_whitespace().collect();
        let (k, value) = match words.as_slice() {
            [] => continue,
            ["map"] => break n,
            ["type", v] if *v == "octile" => (0, 0),
            ["type", v] => return Err(err(n, format!("type must be octile, got {v:?}"))),
            [key @ ("height" | "width"), v] => match v.parse::<usize>() {
                Ok(x) if x > 0 => (if *key == "height" { 1 } else { 2 }, x),
                _ => return Err(err(n, format!("{key} must be a positive integer, got {v:?}"))),
            },
            _ => {
                return Err(err(
                    n,
                    format!(
                        "expected a header line `type octile`, `height H`, `width W` or `map`, got {line:?}"
                    ),
                ))
            }
        };
        if let Some((_, first)) = header[k] {
            return Err(err(n, format!("`{}` given twice (also line {first})", names[k])));
        }
        header[k] = Some((value, n));
    };
    let (height, width) = match header {
        [Some(_), Some((h, _)), Some((w, _))] => (h, w),
        _ => {
            let missing: Vec<&str> = (0..3)
                .filter(|&k| header[k].is_none())
                .map(|k| names[k])
                .collect();
            return Err(err(
                map_line,
                format!("missing header line(s) before `map`: {}", missing.join(", ")),
            ));
        }
    };
    let mut terrain = Vec::new();
    let mut rows = 0usize;
    for (n, line) in lines {
        if rows == height {
            if line.trim().is_empty() {
                continue;
            }
            return Err(err(n, format!("more map rows than the height, {height}")));
        }
        if let Some((col, c)) = line.chars().enumerate().find(|(_, c)| {
            !c.is_ascii() || !(PASSABLE.contains(&(*c as u8)) || BLOCKED.contains(&(*c as u8)))
        }) {
            return Err(err(
                n,
                format!("column {col}: unknown terrain character {c:?} (passable: . G S; blocked: @ O T W)"),
            ));
        }
        if line.len() != width {
            return Err(err(
                n,
                format!(
                    "map row {rows} has {} characters, but the width is {width}",
                    line.len()
                ),
            ));
        }
        terrain.extend_from_slice(line.as_bytes());
        rows += 1;
    }
    if rows < height {
        return Err(err(
            total + 1,
            format!("the file ends after {rows} of {height} map rows"),
        ));
    }
    Ok(GridMap {
        label: label.to_string(),
        width,
        height,
        terrain,
    })
}

/// Parses a `.scen` file (`version 1`, then one agent per line of 9 tab- or
/// space-separated fields); `label` names it in errors and in the entries.
pub fn parse_scen(label: &str, text: &str) -> Result<Vec<ScenEntry>, ImportError> {
    let err = |line: usize, message: String| ImportError::Line {
        file: label.to_string(),
        line,
        message,
    };
    let mut lines = numbered(text).filter(|(_, l)| !l.trim().is_empty());
    match lines.next() {
        None => {
            return Err(ImportError::File {
                file: label.to_string(),
                message: "the file is empty (a scenario starts with `version 1`)".into(),
            })
        }
        Some((n, line)) => match line.split_whitespace().collect::<Vec<_>>().as_slice() {
            ["version", "1" | "1.0"] => {}
            ["version", v] => {
                return Err(err(
                    n,
                    format!("unsupported version {v:?} (expected `version 1`)"),
                ))
            }
            _ => return Err(err(n, format!("expected `version 1` first, got {line:?}"))),
        },
    }
    let mut entries = Vec::new();
    for (n, line) in lines {
        // Tab-separated files may have spaces in the map name.
        let f: Vec<&str> = if line.contains('\t') {
            line.split('\t')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .collect()
        } else {
            line.split_whitespace().collect()
        };
        let [bucket, map, mw, mh, sx, sy, gx, gy, opt] = f.as_slice() else {
            return Err(err(
                n,
                format!(
                    "expected 9 fields (bucket, map, width, height, start x, start y, goal x, goal y, optimal length), got {}",
                    f.len()
                ),
            ));
        };
        let int = |what: &str, v: &str| {
            v.parse::<usize>()
                .map_err(|_| err(n, format!("{what} must be a non-negative integer, got {v:?}")))
        };
        let optimal_length = match opt.parse::<f64>() {
            Ok(x) if x.is_finite() && x >= 0.0 => x,
            _ => {
                return Err(err(
                    n,
                    format!("optimal length must be a number >= 0, got {opt:?}"),
                ))
            }
        };
        entries.push(ScenEntry {
            file: label.to_string(),
            line: n,
            bucket: bucket.parse::<u64>().map_err(|_| {
                err(
                    n,
                    format!("bucket must be a non-negative integer, got {bucket:?}"),
                )
            })?,
            map: map.to_string(),
            map_width: int("map width", mw)?,
            map_height: int("map height", mh)?,
            start: [int("start x", sx)?, int("start y", sy)?],
            goal: [int("goal x", gx)?, int("goal y", gy)?],
            optimal_length,
        });
    }
    if entries.is_empty() {
        return Err(ImportError::File {
            file: label.to_string(),
            message: "lists no agents after `version 1`".into(),
        });
    }
    Ok(entries)
}

/// Connected component of every cell (4-connected, passable cells only;
/// `usize::MAX` for blocked cells), row-major.
fn components(map: &GridMap) -> Vec<usize> {
    let (w, h) = (map.width, map.height);
    let mut comp = vec![usize::MAX; map.terrain.len()];
    let mut next = 0;
    for first in 0..comp.len() {
        if comp[first] != usize::MAX || !map.passable(first % w, first / w) {
            continue;
        }
        comp[first] = next;
        let mut queue = VecDeque::from([first]);
        while let Some(i) = queue.pop_front() {
            let (x, y) = (i % w, i / w);
            let near = [
                (x.wrapping_sub(1), y),
                (x + 1, y),
                (x, y.wrapping_sub(1)),
                (x, y + 1),
            ];
            for (nx, ny) in near {
                if nx < w && ny < h && map.passable(nx, ny) && comp[ny * w + nx] == usize::MAX {
                    comp[ny * w + nx] = next;
                    queue.push_back(ny * w + nx);
                }
            }
        }
        next += 1;
    }
    comp
}

/// The first `agents` entries of `scen` and the cells kept on `map` for them,
/// after checking that every start and goal is a passable cell inside the
/// map, that no two agents share a start or a goal, and that each goal is
/// reachable. The kept cells are the passable ones, only those of the
/// components holding a start when `options.prune`; row-major.
fn chosen_agents<'a>(
    map: &GridMap,
    scen: &'a [ScenEntry],
    agents: usize,
    options: &ImportOptions,
) -> Result<(&'a [ScenEntry], Vec<bool>), ImportError> {
    let scen_file = scen.first().map(|e| e.file.as_str()).unwrap_or("scen");
    let whole = |message: String| ImportError::File {
        file: scen_file.to_string(),
        message,
    };
    if agents == 0 {
        return Err(whole("the number of agents must be at least 1, got 0".into()));
    }
    if agents > MAX_TABLE_ROBOTS {
        let message = format!("at most {MAX_TABLE_ROBOTS} agents are supported, asked for {agents}");
        return Err(match scen.get(MAX_TABLE_ROBOTS) {
            Some(e) => ImportError::Line {
                file: e.file.clone(),
                line: e.line,
                message: format!("agent a{MAX_TABLE_ROBOTS}: {message}"),
            },
            None => whole(message),
        });
    }
    let Some(chosen) = scen.get(..agents) else {
        return Err(whole(format!(
            "asked for {agents} agents, but the file lists only {}",
            scen.len()
        )));
    };
    let (w, h) = (map.width, map.height);
    let comp = components(map);
    let comp_at = |[x, y]: [usize; 2]| comp.get(y * w + x).copied().unwrap_or(usize::MAX);
    for (i, e) in chosen.iter().enumerate() {
        let at = |message: String| ImportError::Line {
            file: e.file.clone(),
            line: e.line,
            message: format!("agent a{i}: {message}"),
        };
        if (e.map_width, e.map_height) != (w, h) {
            return Err(at(format!(
                "the scenario is for a map of width {} and height {}, but {} has width {w} and height {h}",
                e.map_width, e.map_height, map.label
            )));
        }
        for (what, [x, y]) in [("start", e.start), ("goal", e.goal)] {
            match map.terrain(x, y) {
                None => {
                    return Err(at(format!(
                        "{what} (x={x}, y={y}) is outside {} (x must be < {w}, y < {h})",
                        map.label
                    )))
                }
                Some(c) if !PASSABLE.contains(&c) => {
                    return Err(at(format!(
                        "{what} (x={x}, y={y}) is on a blocked cell {:?} of {}",
                        c as char, map.label
                    )))
                }
                Some(_) => {}
            }
        }
        for (j, o) in chosen[..i].iter().enumerate() {
            for (what, mine, theirs) in [("start", e.start, o.start), ("goal", e.goal, o.goal)] {
                if mine == theirs {
                    return Err(at(format!(
                        "{what} (x={}, y={}) is also the {what} of agent a{j} (line {})",
                        mine[0], mine[1], o.line
                    )));
                }
            }
        }
        if comp_at(e.start) != comp_at(e.goal) {
            return Err(at(format!(
                "goal (x={}, y={}) cannot be reached from start (x={}, y={}) on {}",
                e.goal[0], e.goal[1], e.start[0], e.start[1], map.label
            )));
        }
    }
    let reached: Vec<usize> = chosen.iter().map(|e| comp_at(e.start)).collect();
    let kept: Vec<bool> = (0..comp.len())
        .map(|i| comp[i] != usize::MAX && (!options.prune || reached.contains(&comp[i])))
        .collect();
    // A robot needs a second cell: an agent alone on a cell that no other
    // free cell touches (its start is its goal) has nowhere to be but there.
    if kept.iter().filter(|k| **k).count() < 2 {
        if let Some(e) = chosen.first() {
            return Err(ImportError::Line {
                file: e.file.clone(),
                line: e.line,
                message: format!(
                    "agent a0: start and goal (x={}, y={}) are one cell of {} that no other free cell touches; a robot needs at least two cells",
                    e.start[0], e.start[1], map.label
                ),
            });
        }
    }
    Ok((chosen, kept))
}

/// Builds a roadmap scenario from the first `agents` entries of `scen` on
/// `map`: robots `a0, a1, ...` on the shared roadmap [`ROADMAP`], after
/// checking that every start and goal is a passable cell inside the map, that
/// no two agents share a start or a goal, and that each goal is reachable.
pub fn to_scenario(
    name: &str,
    map: &GridMap,
    scen: &[ScenEntry],
    agents: usize,
    options: &ImportOptions,
) -> Result<ScenarioFile, ImportError> {
    let (chosen, kept) = chosen_agents(map, scen, agents, options)?;
    let (w, h) = (map.width, map.height);
    let keep = |x: usize, y: usize| x < w && y < h && kept[y * w + x];
    let mut nodes = BTreeMap::new();
    let mut edges = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if !keep(x, y) {
                continue;
            }
            nodes.insert(node_name(x, y), [x as f64, -(y as f64)]);
            for (nx, ny) in [(x + 1, y), (x, y + 1)] {
                if keep(nx, ny) {
                    edges.push(EdgeFile {
                        from: node_name(x, y),
                        to: node_name(nx, ny),
                        via: Vec::new(),
                    });
                }
            }
        }
    }
    let robots = chosen
        .iter()
        .enumerate()
        .map(|(i, e)| RobotFile {
            name: format!("a{i}"),
            shape: ShapeFile::Disc(DiscFile { radius: RADIUS }),
            speed: 1.0,
            path: None,
            roadmap: Some(RoadmapRef::Named(ROADMAP.to_string())),
            start: Some(StartFile::Node(node_name(e.start[0], e.start[1]))),
            goal: Some(GoalFile::Node(node_name(e.goal[0], e.goal[1]))),
        })
        .collect();
    Ok(ScenarioFile {
        name: name.to_string(),
        dt: 1.0,
        collision_model: CollisionModel::Synchronous,
        robots,
        weights: None,
        roadmaps: Some(BTreeMap::from([(
            ROADMAP.to_string(),
            RoadmapFile { nodes, edges },
        )])),
        loss: Some(LossConvention::Arrival),
        workspace: None,
        lattice: None,
        objective: None,
    })
}

/// The world point of the centre of cell `(x, y)`: `[x, -y]`, as the roadmap
/// import places node `"x,y"`.
fn centre(x: usize, y: usize) -> [f64; 2] {
    [x as f64, -(y as f64)]
}

/// How many lattice points one robot's `grid4` lattice (spacing 1, disc of
/// radius [`RADIUS`], anchored at a cell centre) spans over a `width` x
/// `height` map, as [`crate::model::free`] counts them: `(height + 4) *
/// (width + 5)`.
fn lattice_points(width: usize, height: usize) -> u64 {
    (height as u64 + 4).saturating_mul(width as u64 + 5)
}

/// Builds a free-motion scenario from the first `agents` entries of `scen`
/// on `map`, the same problem as [`to_scenario`] describes: the workspace is
/// the map's extent, the cells not kept (blocked, or when `options.prune`
/// unreachable from every start) obstacles: the union of their unit squares,
/// one rectangle per maximal horizontal run, row by row; robots `a0, a1, ...`
/// are discs of radius [`RADIUS`] at speed 1 with `dt` 1 on `grid4` lattices,
/// starting at their start cell's centre, with a goal disc of radius
/// [`GOAL_RADIUS`] at their goal cell's centre. The checks are those of
/// [`to_scenario`], and the free-motion limits
/// ([`crate::model::free::MAX_LATTICE_POINTS`],
/// [`crate::model::free::MAX_FREE_CELLS`], [`MAX_STATES`]) are checked here,
/// before any geometry, with an error naming the value.
pub fn to_free_scenario(
    name: &str,
    map: &GridMap,
    scen: &[ScenEntry],
    agents: usize,
    options: &ImportOptions,
) -> Result<ScenarioFile, ImportError> {
    use crate::model::free::{MAX_FREE_CELLS, MAX_LATTICE_POINTS};
    let (chosen, kept) = chosen_agents(map, scen, agents, options)?;
    let (w, h) = (map.width, map.height);
    let too_large = |message: String| ImportError::File {
        file: map.label.clone(),
        message: format!("as a free-motion scenario (--free): {message}"),
    };
    let points = lattice_points(w, h);
    if points > MAX_LATTICE_POINTS {
        return Err(too_large(format!(
            "each agent's lattice spans {points} lattice points over the {w}x{h} map; at most {MAX_LATTICE_POINTS} (MAX_LATTICE_POINTS) are supported; import it without --free"
        )));
    }
    let free = kept.iter().filter(|k| **k).count() as u64;
    let k = chosen.len() as u64;
    let states = (0..k).fold(1u64, |s, _| s.saturating_mul(free));
    if states > MAX_STATES {
        return Err(too_large(format!(
            "{k} agents on {free} cells make {states} joint states; at most {MAX_STATES} (MAX_STATES) are supported"
        )));
    }
    let cells = free.saturating_mul(k);
    if cells > MAX_FREE_CELLS {
        let fewer = match MAX_FREE_CELLS / free.max(1) {
            0 => "even one agent's is too large".to_string(),
            1 => "take 1 agent".to_string(),
            n => format!("take at most {n} agents"),
        };
        return Err(too_large(format!(
            "the {k} agents' lattices would hold {k} x {free} = {cells} cells in all (each its own lattice over the {free} free cells); at most {MAX_FREE_CELLS} (MAX_FREE_CELLS) are supported: {fewer}, or import without --free (a roadmap is shared by all agents)"
        )));
    }
    // One rectangle per maximal horizontal run of cells not kept: the union
    // of their unit squares, so the lattices are the same as with one square
    // a cell, but the workspace holds fewer obstacles for the lattice layout
    // to check every point and step against.
    let mut obstacles = Vec::new();
    for y in 0..h {
        let row = &kept[y * w..(y + 1) * w];
        let mut x = 0;
        while x < w {
            if row[x] {
                x += 1;
                continue;
            }
            let run = row[x..].iter().take_while(|k| !**k).count();
            let ([x0, cy], [x1, _]) = (centre(x, y), centre(x + run - 1, y));
            obstacles.push(vec![
                [x0 - 0.5, cy - 0.5],
                [x1 + 0.5, cy - 0.5],
                [x1 + 0.5, cy + 0.5],
                [x0 - 0.5, cy + 0.5],
            ]);
            x += run;
        }
    }
    let robots = chosen
        .iter()
        .enumerate()
        .map(|(i, e)| RobotFile {
            name: format!("a{i}"),
            shape: ShapeFile::Disc(DiscFile { radius: RADIUS }),
            speed: 1.0,
            path: None,
            roadmap: None,
            start: Some(StartFile::Point(centre(e.start[0], e.start[1]))),
            goal: Some(GoalFile::Region(GoalRegionFile {
                center: Some(centre(e.goal[0], e.goal[1])),
                radius: Some(GOAL_RADIUS),
                polygon: None,
            })),
        })
        .collect();
    Ok(ScenarioFile {
        name: name.to_string(),
        dt: 1.0,
        collision_model: CollisionModel::Synchronous,
        robots,
        weights: None,
        roadmaps: None,
        loss: Some(LossConvention::Arrival),
        workspace: Some(WorkspaceFile {
            bounds: [[-0.5, 0.5 - h as f64], [w as f64 - 0.5, 0.5]],
            obstacles,
        }),
        lattice: Some(LatticeKind::Grid4),
        objective: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY_MAP: &str = include_str!("../../tests/data/movingai/tiny-4x4.map");
    const TINY_SCEN: &str = include_str!("../../tests/data/movingai/tiny-4x4.scen");
    const ROOM_MAP: &str = include_str!("../../tests/data/movingai/room-8x8.map");
    const ROOM_SCEN: &str = include_str!("../../tests/data/movingai/room-8x8.scen");

    fn tiny() -> (GridMap, Vec<ScenEntry>) {
        let map = parse_map("tiny-4x4.map", TINY_MAP).unwrap();
        let scen = parse_scen("tiny-4x4.scen", TINY_SCEN).unwrap();
        (map, scen)
    }

    fn map_err(text: &str) -> String {
        parse_map("room.map", text).unwrap_err().to_string()
    }

    fn scen_err(text: &str) -> String {
        parse_scen("room.scen", text).unwrap_err().to_string()
    }

    fn import_err(map: &GridMap, scen: &str, agents: usize) -> String {
        let scen = parse_scen("x.scen", scen).unwrap();
        to_scenario("x", map, &scen, agents, &ImportOptions::default())
            .unwrap_err()
            .to_string()
    }

    /// Shortest 4-connected path length from `s` to `g` on the map's passable cells.
    fn bfs(map: &GridMap, s: [usize; 2], g: [usize; 2]) -> Option<usize> {
        let mut dist = BTreeMap::from([(s, 0usize)]);
        let mut queue = VecDeque::from([s]);
        while let Some([x, y]) = queue.pop_front() {
            let d = dist[&[x, y]];
            if [x, y] == g {
                return Some(d);
            }
            for n in [
                [x.wrapping_sub(1), y],
                [x + 1, y],
                [x, y.wrapping_sub(1)],
                [x, y + 1],
            ] {
                if map.passable(n[0], n[1]) && !dist.contains_key(&n) {
                    dist.insert(n, d + 1);
                    queue.push_back(n);
                }
            }
        }
        None
    }

    #[test]
    fn parses_tiny_map_and_scen() {
        let (map, scen) = tiny();
        assert_eq!((map.width(), map.height(), map.label()), (4, 4, "tiny-4x4.map"));
        assert_eq!(map.passable_count(), 14);
        assert!(!map.passable(1, 1) && !map.passable(2, 2) && map.passable(3, 0));
        assert_eq!(map.terrain(1, 1), Some(b'@'));
        assert_eq!(map.terrain(4, 0), None);
        assert_eq!(scen.len(), 4);
        let e = &scen[3];
        assert_eq!(
            (e.file.as_str(), e.line, e.bucket, e.map.as_str()),
            ("tiny-4x4.scen", 5, 1, "tiny-4x4.map")
        );
        assert_eq!(
            (e.map_width, e.map_height, e.start, e.goal, e.optimal_length),
            (4, 4, [1, 2], [3, 2], 4.0)
        );
        // Space-separated, `version 1.0`, CRLF and swamp terrain also parse.
        let map = parse_map("s.map", "type octile\r\nheight 1\r\nwidth 3\r\nmap\r\n.SG\r\n").unwrap();
        assert_eq!(map.passable_count(), 3);
        let scen = parse_scen("s.scen", "version 1.0\n\n0 s.map 3 1 0 0 2 0 2.0\n").unwrap();
        assert_eq!((scen[0].start, scen[0].goal, scen[0].line), ([0, 0], [2, 0], 3));
    }

    #[test]
    fn fixture_optimal_lengths_are_shortest_paths() {
        for (m, s, name) in [(TINY_MAP, TINY_SCEN, "tiny"), (ROOM_MAP, ROOM_SCEN, "room")] {
            let map = parse_map(name, m).unwrap();
            let scen = parse_scen(name, s).unwrap();
            assert_eq!(scen.len(), 4);
            for e in &scen {
                assert_eq!(
                    bfs(&map, e.start, e.goal).map(|d| d as f64),
                    Some(e.optimal_length),
                    "{e:?}"
                );
            }
        }
    }

    #[test]
    fn builds_a_scenario_that_loads() {
        let (map, scen) = tiny();
        let file = to_scenario("tiny", &map, &scen, 4, &ImportOptions::default()).unwrap();
        let grid = &file.roadmaps.as_ref().unwrap()[ROADMAP];
        // 14 passable cells; 8 horizontal and 8 vertical neighbour pairs.
        assert_eq!((grid.nodes.len(), grid.edges.len()), (14, 16));
        assert_eq!(grid.nodes["3,2"], [3.0, -2.0]);
        assert!(grid.edges.iter().all(|e| e.via.is_empty()));
        assert_eq!(file.robots[3].start, Some(StartFile::Node("1,2".into())));
        assert_eq!(file.robots[3].goal, Some(GoalFile::Node("3,2".into())));
        assert_eq!(
            (file.dt, file.loss, file.weights.is_none()),
            (1.0, Some(LossConvention::Arrival), true)
        );
        let json = serde_json::to_string_pretty(&file).unwrap();
        let s = crate::model::scenario::parse("x.json", &json).unwrap();
        assert_eq!(s.robots.len(), 4);
        assert!(s.is_roadmap());
        assert_eq!(s.robots[1].name, "a1");

        let map = parse_map("room-8x8.map", ROOM_MAP).unwrap();
        let scen = parse_scen("room-8x8.scen", ROOM_SCEN).unwrap();
        let file = to_scenario("room", &map, &scen, 4, &ImportOptions::default()).unwrap();
        let grid = &file.roadmaps.as_ref().unwrap()[ROADMAP];
        assert_eq!((grid.nodes.len(), grid.edges.len()), (52, 70));
        let json = serde_json::to_string(&file).unwrap();
        assert_eq!(
            crate::model::scenario::parse("room.json", &json)
                .unwrap()
                .robots
                .len(),
            4
        );
    }

    #[test]
    fn free_import_writes_rows_of_blocked_cells_as_rectangles() {
        // Column 2 walls off the right two columns; row 1 has a run of two.
        let map = parse_map("cut.map", "type octile\nheight 2\nwidth 5\nmap\n..@..\n.@@..\n").unwrap();
        let scen = parse_scen("cut.scen", "version 1\n0\tcut.map\t5\t2\t0\t0\t0\t1\t1\n").unwrap();
        let obstacles = |prune| {
            let f = to_free_scenario("cut", &map, &scen, 1, &ImportOptions { prune }).unwrap();
            let ws = f.workspace.unwrap();
            assert_eq!(ws.bounds, [[-0.5, -1.5], [4.5, 0.5]]);
            assert_eq!(f.robots[0].start, Some(StartFile::Point([0.0, -0.0])));
            ws.obstacles
        };
        let sq = |x0: f64, x1: f64, y: f64| vec![[x0, y - 0.5], [x1, y - 0.5], [x1, y + 0.5], [x0, y + 0.5]];
        assert_eq!(obstacles(false), vec![sq(1.5, 2.5, 0.0), sq(0.5, 2.5, -1.0)]);
        // Pruned, the cut-off cells join the runs.
        assert_eq!(obstacles(true), vec![sq(1.5, 4.5, 0.0), sq(0.5, 4.5, -1.0)]);
    }

    #[test]
    fn prune_drops_unreachable_cells() {
        // A wall column cuts off the right two columns.
        let map = parse_map("cut.map", "type octile\nheight 2\nwidth 5\nmap\n..@..\n..@..\n").unwrap();
        let scen = parse_scen("cut.scen", "version 1\n0\tcut.map\t5\t2\t0\t0\t1\t1\t2\n").unwrap();
        let count = |prune| {
            let f = to_scenario("cut", &map, &scen, 1, &ImportOptions { prune }).unwrap();
            let g = &f.roadmaps.as_ref().unwrap()[ROADMAP];
            (g.nodes.len(), g.edges.len())
        };
        assert_eq!(count(true), (4, 4));
        assert_eq!(count(false), (8, 8));
        let e = import_err(&map, "version 1\n0\tcut.map\t5\t2\t0\t0\t4\t1\t0\n", 1);
        assert_eq!(
            e,
            "x.scen: line 2: agent a0: goal (x=4, y=1) cannot be reached from start (x=0, y=0) on cut.map"
        );
    }

    #[test]
    fn map_errors_name_file_and_line() {
        assert_eq!(
            map_err("type octile\nheight 4\nwidth x\nmap\n"),
            "room.map: line 3: width must be a positive integer, got \"x\""
        );
        let e = map_err("type octile\nwidth 4\nmap\n....\n");
        assert_eq!(e, "room.map: line 3: missing header line(s) before `map`: height");
        let e = map_err("type grid\n");
        assert_eq!(e, "room.map: line 1: type must be octile, got \"grid\"");
        assert!(map_err("").starts_with("room.map: line 1: the file ends before the `map` line"));
        assert!(map_err("hello world\n").starts_with("room.map: line 1: expected a header line"));
        assert!(map_err("height 2\nheight 3\n")
            .starts_with("room.map: line 2: `height` given twice (also line 1)"));
        let head = "type octile\nheight 2\nwidth 3\nmap\n";
        let e = map_err(&format!("{head}...\n..\n"));
        assert_eq!(
            e,
            "room.map: line 6: map row 1 has 2 characters, but the width is 3"
        );
        let e = map_err(&format!("{head}...\n.x.\n"));
        assert!(
            e.starts_with("room.map: line 6: column 1: unknown terrain character 'x'"),
            "{e}"
        );
        let e = map_err(&format!("{head}...\n"));
        assert_eq!(e, "room.map: line 6: the file ends after 1 of 2 map rows");
        let e = map_err(&format!("{head}...\n...\n...\n"));
        assert_eq!(e, "room.map: line 7: more map rows than the height, 2");
    }

    #[test]
    fn scen_errors_name_file_and_line() {
        assert!(scen_err("").starts_with("room.scen: the file is empty"));
        assert_eq!(
            scen_err("version 2\n"),
            "room.scen: line 1: unsupported version \"2\" (expected `version 1`)"
        );
        assert!(
            scen_err("0 a.map 4 4 0 0 1 1 2\n").starts_with("room.scen: line 1: expected `version 1` first")
        );
        assert!(scen_err("version 1\n").starts_with("room.scen: lists no agents"));
        let e = scen_err("version 1\n0\ta.map\t4\t4\t0\t0\t1\t1\n");
        assert!(e.starts_with("room.scen: line 2: expected 9 fields"), "{e}");
        let e = scen_err("version 1\n0\ta.map\t4\t4\t0\t-1\t1\t1\t2\n");
        assert_eq!(
            e,
            "room.scen: line 2: start y must be a non-negative integer, got \"-1\""
        );
        let e = scen_err("version 1\n0\ta.map\t4\t4\t0\t0\t1\t1\tNaN\n");
        assert_eq!(
            e,
            "room.scen: line 2: optimal length must be a number >= 0, got \"NaN\""
        );
    }

    #[test]
    fn import_errors_name_file_line_and_agent() {
        let (map, _) = tiny();
        let line = |sx: usize, sy: usize, gx: usize, gy: usize| {
            format!("0\ttiny-4x4.map\t4\t4\t{sx}\t{sy}\t{gx}\t{gy}\t0\n")
        };
        let e = import_err(
            &map,
            &format!("version 1\n{}{}", line(0, 0, 3, 3), line(1, 1, 0, 3)),
            2,
        );
        assert_eq!(
            e,
            "x.scen: line 3: agent a1: start (x=1, y=1) is on a blocked cell '@' of tiny-4x4.map"
        );
        let e = import_err(&map, &format!("version 1\n{}", line(0, 0, 4, 3)), 1);
        assert_eq!(
            e,
            "x.scen: line 2: agent a0: goal (x=4, y=3) is outside tiny-4x4.map (x must be < 4, y < 4)"
        );
        let e = import_err(&map, "version 1\n0\ttiny-4x4.map\t5\t4\t0\t0\t1\t0\t1\n", 1);
        assert_eq!(
            e,
            "x.scen: line 2: agent a0: the scenario is for a map of width 5 and height 4, but tiny-4x4.map has width 4 and height 4"
        );
        let e = import_err(
            &map,
            &format!("version 1\n{}{}", line(0, 0, 3, 3), line(0, 0, 0, 3)),
            2,
        );
        assert_eq!(
            e,
            "x.scen: line 3: agent a1: start (x=0, y=0) is also the start of agent a0 (line 2)"
        );
        let e = import_err(
            &map,
            &format!("version 1\n{}{}", line(0, 0, 3, 3), line(1, 0, 3, 3)),
            2,
        );
        assert_eq!(
            e,
            "x.scen: line 3: agent a1: goal (x=3, y=3) is also the goal of agent a0 (line 2)"
        );
        let nine: String = (0..9).map(|i| line(i % 4, [0, 3][i / 4 % 2], 0, 0)).collect();
        let e = import_err(&map, &format!("version 1\n{nine}"), 9);
        assert_eq!(
            e,
            "x.scen: line 10: agent a8: at most 8 agents are supported, asked for 9"
        );
        let e = import_err(&map, &format!("version 1\n{}", line(0, 0, 3, 3)), 2);
        assert_eq!(e, "x.scen: asked for 2 agents, but the file lists only 1");
        let e = import_err(&map, &format!("version 1\n{}", line(0, 0, 3, 3)), 0);
        assert_eq!(e, "x.scen: the number of agents must be at least 1, got 0");
    }

    #[test]
    fn never_panics_on_truncated_or_odd_input() {
        for text in [
            TINY_MAP,
            ROOM_MAP,
            TINY_SCEN,
            ROOM_SCEN,
            "type octile\nheight 99999999999999999999\n",
        ] {
            for (end, _) in text.char_indices() {
                let _ = parse_map("m", &text[..end]);
                let _ = parse_scen("s", &text[..end]);
            }
        }
        let _ = parse_map("m", "\u{feff}type octile\nheight 1\nwidth 1\nmap\né\n");
        let _ = parse_scen("s", "version 1\n\u{0}\t\t\t\t\t\t\t\t\n");
    }
}
