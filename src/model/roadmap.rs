//! Robots on independent roadmaps (docs/design.md, "The roadmap DP", paper §IV).
//!
//! A roadmap is a graph of named nodes joined by undirected polyline edges.
//! [`Roadmap`] is the validated form of a scenario's roadmap; [`crate::model::cells`] cuts
//! each robot's roadmap into the cells of its *cell graph* (a robot halts or
//! moves to a neighbouring cell each stage, either way along an edge, any
//! incident edge at a node); [`crate::cspace::roadmap`] builds the pairwise validity tables
//! over those cell graphs, so the roadmap solver never calls geometry.

use std::collections::{BTreeMap, VecDeque};
use std::sync::Arc;

use crate::model::geometry::Path;
use crate::model::scenario::{Problem, RoadmapFile};

/// Most incident steps one cell may have: actions are one byte, 0 = halt.
pub(crate) const MAX_DEGREE: usize = 254;

/// A node of a validated roadmap.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Name from the scenario.
    pub name: String,
    /// Position `[x, y]`.
    pub at: [f64; 2],
}

/// An edge of a validated roadmap.
#[derive(Clone, Debug)]
pub struct Edge {
    /// Node index it starts at (cells are cut from here).
    pub from: usize,
    /// Node index it ends at.
    pub to: usize,
    /// Its polyline, from `from` to `to`.
    pub path: Path,
}

/// A validated roadmap: every edge joins two different, known nodes with a
/// polyline of non-zero segments, and no two edges join the same pair.
#[derive(Clone, Debug)]
pub struct Roadmap {
    /// Where it was declared: `roadmaps.NAME`, or `robots[i].roadmap` when inline.
    pub label: String,
    /// Nodes, in name order.
    pub nodes: Vec<Node>,
    /// Edges, in file order.
    pub edges: Vec<Edge>,
}

impl Roadmap {
    /// Index of the node called `name`.
    pub(crate) fn node(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    /// Whether `to` can be reached from `from` along edges.
    pub(crate) fn connected(&self, from: usize, to: usize) -> bool {
        let mut adj = vec![Vec::new(); self.nodes.len()];
        for e in &self.edges {
            adj[e.from].push(e.to);
            adj[e.to].push(e.from);
        }
        let mut seen = vec![false; self.nodes.len()];
        let mut queue = VecDeque::from([from]);
        seen[from] = true;
        while let Some(n) = queue.pop_front() {
            if n == to {
                return true;
            }
            for &m in &adj[n] {
                if !seen[m] {
                    seen[m] = true;
                    queue.push_back(m);
                }
            }
        }
        false
    }

    /// A one-edge roadmap along a fixed path, from node `start` to node `goal`
    /// (how a fixed-path robot takes part in a roadmap scenario: it may also back up).
    pub(crate) fn from_path(label: String, path: Path) -> Roadmap {
        let (a, b) = (path.start_pose(), path.end_pose());
        Roadmap {
            label,
            nodes: vec![
                Node {
                    name: "start".into(),
                    at: [a.x, a.y],
                },
                Node {
                    name: "goal".into(),
                    at: [b.x, b.y],
                },
            ],
            edges: vec![Edge { from: 0, to: 1, path }],
        }
    }
}

/// A robot's place on a roadmap.
#[derive(Clone, Debug)]
pub struct RobotRoadmap {
    /// The roadmap (shared between robots that name the same one).
    pub map: Arc<Roadmap>,
    /// Start node index.
    pub start: usize,
    /// Goal node index (for a free-motion robot, the designated cell of
    /// its goal set: where the table's strategies end when they can).
    pub goal: usize,
    /// Every goal node: `[goal]` on a roadmap, the goal set of a
    /// free-motion robot (it includes `goal`).
    pub goals: Vec<usize>,
}

/// Validates a roadmap declared at `label` (a field path), adding every problem found.
pub(crate) fn check(label: &str, file: &RoadmapFile, problems: &mut Vec<Problem>) -> Option<Roadmap> {
    let before = problems.len();
    let mut bad = |field: String, message: String| problems.push(Problem { field, message });
    let mut nodes = Vec::with_capacity(file.nodes.len());
    if file.nodes.is_empty() {
        bad(format!("{label}.nodes"), "must list at least one node".into());
    }
    for (name, at) in &file.nodes {
        if name.trim().is_empty() {
            bad(format!("{label}.nodes"), "node names must not be empty".into());
        }
        if let Some(v) = at.iter().find(|v| !v.is_finite()) {
            bad(
                format!("{label}.nodes.{name}"),
                format!("must be finite numbers, got {v}"),
            );
        }
        nodes.push(Node {
            name: name.clone(),
            at: *at,
        });
    }
    let index: BTreeMap<&str, usize> = file
        .nodes
        .keys()
        .enumerate()
        .map(|(k, n)| (n.as_str(), k))
        .collect();
    let mut edges = Vec::with_capacity(file.edges.len());
    let mut seen: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut degree = vec![0usize; nodes.len()];
    for (k, e) in file.edges.iter().enumerate() {
        let at = format!("{label}.edges[{k}]");
        let from = index.get(e.from.as_str()).copied();
        let to = index.get(e.to.as_str()).copied();
        for (end, name, idx) in [("from", &e.from, from), ("to", &e.to, to)] {
            if idx.is_none() {
                let known: Vec<&str> = index.keys().copied().take(8).collect();
                bad(
                    at.clone(),
                    format!(
                        "unknown node {name:?} as its {end} node (nodes: {}{})",
                        known.join(", "),
                        if index.len() > 8 { ", ..." } else { "" }
                    ),
                );
            }
        }
        let (Some(from), Some(to)) = (from, to) else {
            continue;
        };
        if from == to {
            bad(
                at.clone(),
                format!(
                    "joins node {:?} to itself; an edge joins two different nodes",
                    e.from
                ),
            );
            continue;
        }
        let key = (from.min(to), from.max(to));
        if let Some(first) = seen.get(&key) {
            bad(
                at.clone(),
                format!(
                    "duplicate edge between {:?} and {:?} (also {label}.edges[{first}])",
                    e.from, e.to
                ),
            );
            continue;
        }
        seen.insert(key, k);
        let mut points: Vec<Vec<f64>> = Vec::with_capacity(e.via.len() + 2);
        points.push(nodes[from].at.to_vec());
        points.extend(e.via.iter().map(|p| p.to_vec()));
        points.push(nodes[to].at.to_vec());
        match Path::from_waypoints(&points) {
            Ok(path) => {
                degree[from] += 1;
                degree[to] += 1;
                edges.push(Edge { from, to, path });
            }
            Err((_, msg)) => {
                let msg = if msg.contains("zero-length") {
                    format!(
                        "has a zero-length segment (from {:?} to {:?}: a point repeats the one before it)",
                        e.from, e.to
                    )
                } else {
                    msg
                };
                bad(at, msg);
            }
        }
    }
    for (n, d) in degree.iter().enumerate() {
        if *d > MAX_DEGREE {
            bad(
                format!("{label}.nodes.{}", nodes[n].name),
                format!("has {d} edges; at most {MAX_DEGREE} are supported"),
            );
        }
    }
    if problems.len() > before {
        return None;
    }
    Some(Roadmap {
        label: label.to_string(),
        nodes,
        edges,
    })
}
