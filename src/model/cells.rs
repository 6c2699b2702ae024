//! The cells of every robot: the one place that cuts a path or a roadmap
//! into the cells a robot occupies at stage boundaries.
//!
//! On a fixed path, cell `c` lies at arc length `min(c * speed * dt, length)`
//! for `c = 0..=n`, `n = ceil(length / (speed * dt))` ([`cell_count`],
//! [`cell_arc`]).
//!
//! On a roadmap (docs/reference.md, "Roadmap scenarios"):
//! Cells `0..nodes` are the roadmap's nodes, in node order. Each edge of
//! length l is cut into `k = ceil(l / (speed * dt))` steps from its `from`
//! node; its `k - 1` interior cells follow, edge by edge. A *step* is one
//! stage's move between neighbouring cells of an edge, in either direction;
//! the last step of an edge may be shorter than `speed * dt`, and a robot
//! covers it at its speed and then waits. Action `k > 0` of a robot at cell
//! `c` is the k-th step out of `c` in [`RoadmapGeometry::steps_from`].
//!
//! [`RoadmapGeometry`] is what a table records per robot (so trackers and
//! plots can move the robot exactly as the build assumed); [`CellGraph`] adds
//! the paths and stage motions built from it.

use serde::{Deserialize, Serialize};

use crate::model::geometry::{Motion, Path, Pose};
use crate::model::math::Real;

use super::roadmap::{RobotRoadmap, MAX_DEGREE};

/// Index of the last cell of a path of `length` metres at `speed` and `dt`:
/// `ceil(length / (speed * dt))`, guarding exact multiples against rounding up.
pub fn cell_count(length: Real, speed: Real, dt: Real) -> u64 {
    let steps = length / (speed * dt);
    ((steps - 1e-9).ceil().max(1.0)) as u64
}

/// Arc length of cell `c` of a robot whose last cell is `last`, on a path of
/// `length` metres covering `per_stage` metres per stage.
pub fn cell_arc(c: u32, last: u32, length: Real, per_stage: Real) -> Real {
    if c >= last {
        length
    } else {
        (c as Real * per_stage).min(length)
    }
}

/// Why a roadmap cell graph recorded in a table cannot be trusted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RoadmapGeometryError {
    /// The graph and the metadata disagree on the robot's cells.
    #[error("{graph} cells in the graph, {meta} in the metadata")]
    CellCount {
        /// Cells in the graph.
        graph: u32,
        /// Cells in the metadata.
        meta: u32,
    },
    /// Start or goal is not a cell.
    #[error("start {start} / goal {goal} outside {cells} cells")]
    StartGoal {
        /// Start cell.
        start: u32,
        /// Goal cell.
        goal: u32,
        /// Cells.
        cells: u32,
    },
    /// Node names, node positions and cells do not fit together.
    #[error("{nodes} nodes, {positions} node positions, {cells} cells")]
    Nodes {
        /// Node names.
        nodes: usize,
        /// Node positions.
        positions: usize,
        /// Cells.
        cells: u32,
    },
    /// A node position is NaN or infinite.
    #[error("a node position is not finite")]
    NodePosition,
    /// The per-cell step offsets do not partition the steps.
    #[error("step offsets are not a partition of the {steps} steps")]
    StepOffsets {
        /// Steps recorded.
        steps: usize,
    },
    /// A cell has more steps than an action byte can name.
    #[error("cell {cell} has {steps} steps")]
    Degree {
        /// The cell.
        cell: usize,
        /// Its steps.
        steps: u32,
    },
    /// The step offsets stop short of (or past) the steps.
    #[error("step offsets end at {end}, not at {steps}")]
    StepOffsetsEnd {
        /// Where they end.
        end: u32,
        /// Steps recorded.
        steps: usize,
    },
    /// An edge without two finite waypoints.
    #[error("edge {edge} does not have two finite waypoints")]
    Edge {
        /// Edge index.
        edge: usize,
    },
    /// An edge's waypoints do not make a path.
    #[error("edge {edge}: {problem}")]
    EdgePath {
        /// Edge index.
        edge: usize,
        /// What the path check said.
        problem: String,
    },
    /// A step points outside the cells or edges, or has a non-finite arc.
    #[error("step {step:?} out of range")]
    Step {
        /// The step.
        step: StepMeta,
    },
}

/// One step out of a cell: where it leads and where along which edge.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepMeta {
    /// Cell it leads to.
    pub to: u32,
    /// Edge it runs along.
    pub edge: u32,
    /// Arc length along the edge (measured from its `from` node) where it starts.
    pub from_arc: f64,
    /// Arc length along the edge where it ends.
    pub to_arc: f64,
}

/// A robot's cell graph as a table records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadmapGeometry {
    /// Node names, cells `0..nodes.len()`.
    pub nodes: Vec<String>,
    /// Node positions `[x, y]`, in the same order.
    pub node_at: Vec<[f64; 2]>,
    /// Each edge's waypoints `[x, y, theta]`, from its `from` node to its `to` node.
    pub edges: Vec<Vec<[f64; 3]>>,
    /// Start cell.
    pub start: u32,
    /// Goal cell.
    pub goal: u32,
    /// Steps out of cell `c` are `steps[step_offsets[c]..step_offsets[c + 1]]`.
    pub step_offsets: Vec<u32>,
    /// Every step, grouped by the cell it leaves.
    pub steps: Vec<StepMeta>,
}

impl RoadmapGeometry {
    /// Number of cells.
    pub fn cells(&self) -> u32 {
        self.step_offsets.len().saturating_sub(1) as u32
    }

    /// How many action bytes a robot on this graph uses: 0 (halt) and one
    /// per step out of its busiest cell. A navigation-function table packs
    /// the robots' actions into one number in this radix (robot 0 most
    /// significant).
    pub fn action_radix(&self) -> u32 {
        1 + (0..self.cells())
            .map(|c| self.steps_from(c).len() as u32)
            .max()
            .unwrap_or(0)
    }

    /// The steps out of cell `c` (empty for an unknown cell).
    pub fn steps_from(&self, c: u32) -> &[StepMeta] {
        let c = c as usize;
        match (self.step_offsets.get(c), self.step_offsets.get(c + 1)) {
            (Some(a), Some(b)) if a <= b && (*b as usize) <= self.steps.len() => {
                &self.steps[*a as usize..*b as usize]
            }
            _ => &[],
        }
    }

    /// Checks every index and number, so a table's recorded geometry can be
    /// trusted; says what is wrong otherwise.
    pub(crate) fn check(&self, cells: u32) -> Result<(), RoadmapGeometryError> {
        use RoadmapGeometryError as E;
        if self.cells() != cells {
            return Err(E::CellCount {
                graph: self.cells(),
                meta: cells,
            });
        }
        if self.start >= cells || self.goal >= cells {
            return Err(E::StartGoal {
                start: self.start,
                goal: self.goal,
                cells,
            });
        }
        if self.nodes.len() > cells as usize || self.node_at.len() != self.nodes.len() {
            return Err(E::Nodes {
                nodes: self.nodes.len(),
                positions: self.node_at.len(),
                cells,
            });
        }
        if self.node_at.iter().flatten().any(|v| !v.is_finite()) {
            return Err(E::NodePosition);
        }
        let mut prev = 0u32;
        for (c, w) in self.step_offsets.iter().enumerate() {
            if (c == 0 && *w != 0) || *w < prev || *w as usize > self.steps.len() {
                return Err(E::StepOffsets {
                    steps: self.steps.len(),
                });
            }
            if *w - prev > MAX_DEGREE as u32 {
                return Err(E::Degree {
                    cell: c - 1,
                    steps: w - prev,
                });
            }
            prev = *w;
        }
        if prev as usize != self.steps.len() {
            return Err(E::StepOffsetsEnd {
                end: prev,
                steps: self.steps.len(),
            });
        }
        for (k, e) in self.edges.iter().enumerate() {
            if e.len() < 2 || e.iter().flatten().any(|v| !v.is_finite()) {
                return Err(E::Edge { edge: k });
            }
        }
        for s in &self.steps {
            if s.to >= cells
                || s.edge as usize >= self.edges.len()
                || !s.from_arc.is_finite()
                || !s.to_arc.is_finite()
            {
                return Err(E::Step { step: *s });
            }
        }
        Ok(())
    }
}

/// A robot's cell graph with its paths and stage motions.
#[derive(Clone, Debug)]
pub struct CellGraph {
    /// The graph as recorded in tables.
    pub geometry: RoadmapGeometry,
    /// Pose at each cell.
    pub poses: Vec<Pose>,
    /// The motion of each step, in the order of `geometry.steps`.
    pub motions: Vec<Motion>,
    /// Each edge's path, and the same reversed.
    paths: Vec<(Path, Path)>,
    per_stage: Real,
}

impl CellGraph {
    /// Cuts a robot's roadmap into cells at `speed` metres per second and stages of `dt`.
    pub(crate) fn layout(route: &RobotRoadmap, speed: Real, dt: Real) -> CellGraph {
        let map = &route.map;
        let per_stage = speed * dt;
        let nodes = map.nodes.len();
        // Cells of each edge, in order from its `from` node: (cell, arc).
        let mut next_cell = nodes as u32;
        let mut along: Vec<Vec<(u32, Real)>> = Vec::with_capacity(map.edges.len());
        for e in &map.edges {
            let len = e.path.length();
            let k = cell_count(len, speed, dt) as u32;
            let mut cells = vec![(e.from as u32, 0.0)];
            for step in 1..k {
                cells.push((next_cell, step as Real * per_stage));
                next_cell += 1;
            }
            cells.push((e.to as u32, len));
            along.push(cells);
        }
        let total = next_cell as usize;
        let mut out: Vec<Vec<StepMeta>> = vec![Vec::new(); total];
        for (e, cells) in along.iter().enumerate() {
            for w in cells.windows(2) {
                let ((a, sa), (b, sb)) = (w[0], w[1]);
                out[a as usize].push(StepMeta {
                    to: b,
                    edge: e as u32,
                    from_arc: sa,
                    to_arc: sb,
                });
                out[b as usize].push(StepMeta {
                    to: a,
                    edge: e as u32,
                    from_arc: sb,
                    to_arc: sa,
                });
            }
        }
        let mut step_offsets = Vec::with_capacity(total + 1);
        let mut steps = Vec::new();
        step_offsets.push(0);
        for o in out {
            steps.extend(o);
            step_offsets.push(steps.len() as u32);
        }
        let geometry = RoadmapGeometry {
            nodes: map.nodes.iter().map(|n| n.name.clone()).collect(),
            node_at: map.nodes.iter().map(|n| n.at).collect(),
            edges: map.edges.iter().map(|e| e.path.waypoints()).collect(),
            start: route.start as u32,
            goal: route.goal as u32,
            step_offsets,
            steps,
        };
        let paths = map
            .edges
            .iter()
            .map(|e| (e.path.clone(), reversed(&e.path)))
            .collect();
        Self::assemble(geometry, paths, per_stage)
    }

    /// The goal set of a robot on `route`, sorted: `[goal]` on a roadmap,
    /// every cell of the goal region for a free-motion robot (the cells of
    /// [`CellGraph::layout`] begin with the roadmap's nodes, so a goal node
    /// is the cell of the same number).
    pub(crate) fn goal_set_of(route: &RobotRoadmap) -> Vec<u32> {
        let mut set: Vec<u32> = route.goals.iter().map(|c| *c as u32).collect();
        set.push(route.goal as u32);
        set.sort_unstable();
        set.dedup();
        set
    }

    /// Rebuilds the cell graph a table recorded (`geometry` must have passed
    /// [`RoadmapGeometry::check`]).
    pub(crate) fn from_geometry(
        geometry: RoadmapGeometry,
        speed: Real,
        dt: Real,
    ) -> Result<CellGraph, RoadmapGeometryError> {
        let mut paths = Vec::with_capacity(geometry.edges.len());
        for (k, e) in geometry.edges.iter().enumerate() {
            let w: Vec<Vec<f64>> = e.iter().map(|p| p.to_vec()).collect();
            let path = Path::from_waypoints(&w)
                .map_err(|(_, problem)| RoadmapGeometryError::EdgePath { edge: k, problem })?;
            let back = reversed(&path);
            paths.push((path, back));
        }
        Ok(Self::assemble(geometry, paths, speed * dt))
    }

    fn assemble(geometry: RoadmapGeometry, paths: Vec<(Path, Path)>, per_stage: Real) -> CellGraph {
        let mut g = CellGraph {
            geometry,
            poses: Vec::new(),
            motions: Vec::new(),
            paths,
            per_stage,
        };
        let cells = g.geometry.cells();
        g.poses = (0..cells)
            .map(|c| match g.geometry.steps_from(c).first() {
                Some(s) => g.paths[s.edge as usize].0.pose_at(s.from_arc),
                None => {
                    let at = g.geometry.node_at.get(c as usize).copied().unwrap_or([0.0; 2]);
                    Pose {
                        x: at[0],
                        y: at[1],
                        theta: 0.0,
                    }
                }
            })
            .collect();
        g.motions = g.geometry.steps.iter().map(|s| g.motion(s)).collect();
        g
    }

    /// Number of cells.
    pub fn cells(&self) -> u32 {
        self.geometry.cells()
    }

    /// The stage motion of a step.
    pub(crate) fn motion(&self, s: &StepMeta) -> Motion {
        let (fwd, back) = &self.paths[s.edge as usize];
        if s.to_arc >= s.from_arc {
            Motion::along(fwd, s.from_arc, s.to_arc, self.per_stage)
        } else {
            let len = fwd.length();
            Motion::along(back, len - s.from_arc, len - s.to_arc, self.per_stage)
        }
    }

    /// Stages from every cell to the goal along the cell graph (`u32::MAX`
    /// where the goal cannot be reached).
    pub(crate) fn stages_to_goal(&self) -> Vec<u32> {
        self.stages_to(&[self.geometry.goal])
    }

    /// Stages from every cell to the nearest cell of `set` along the cell
    /// graph (`u32::MAX` where no cell of it can be reached).
    pub(crate) fn stages_to(&self, set: &[u32]) -> Vec<u32> {
        let mut dist = vec![u32::MAX; self.cells() as usize];
        for &g in set {
            dist[g as usize] = 0;
        }
        let mut queue: std::collections::VecDeque<u32> = set.iter().copied().collect();
        while let Some(c) = queue.pop_front() {
            // Steps come in both directions: c's neighbours are the cells with a step into c.
            for s in self.geometry.steps_from(c) {
                if dist[s.to as usize] == u32::MAX {
                    dist[s.to as usize] = dist[c as usize] + 1;
                    queue.push_back(s.to);
                }
            }
        }
        dist
    }

    /// Index into `geometry.steps` of the step from `from` to `to`, if they are neighbours.
    pub(crate) fn step_between(&self, from: u32, to: u32) -> Option<usize> {
        let base = *self.geometry.step_offsets.get(from as usize)? as usize;
        self.geometry
            .steps_from(from)
            .iter()
            .position(|s| s.to == to)
            .map(|k| base + k)
    }
}

/// The same polyline, walked the other way.
fn reversed(path: &Path) -> Path {
    let w: Vec<Vec<f64>> = path.waypoints().iter().rev().map(|p| p.to_vec()).collect();
    // Reversing a valid path keeps every segment's length, so this cannot fail.
    Path::from_waypoints(&w).unwrap_or_else(|_| path.clone())
}
