//! The simulated tracker's motion as a pure state machine: where the robot
//! is along its path or roadmap edges, how a command moves it over time, and
//! what it reports. It reads no clock and does no I/O; the process loop
//! ([`crate::fleet::tracker::run`]) feeds it commands and the time, and sends
//! the progress reports and pose telemetry it returns.

use std::time::Duration;

use crate::fleet::ipc::{command_kind, progress_status, Command, PoseReport, Progress};
use crate::fleet::stage::Clock;
use crate::model::cells::{cell_arc, CellGraph, RoadmapGeometry, RoadmapGeometryError};
use crate::model::geometry::{Path, Pose};
use crate::table::TableMeta;

/// Why the robot's ground (path or roadmap) in a table is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GroundError {
    /// The robot's fixed path does not make a path.
    #[error("path in the table: {problem}")]
    Path {
        /// What the path check said.
        problem: String,
    },
    /// The roadmap section has no cell graph for this robot.
    #[error("roadmap section has {robots} cell graphs, none for this robot")]
    NoRoadmap {
        /// Graphs in the section.
        robots: usize,
    },
    /// The robot's cell graph is unusable.
    #[error("roadmap in the table: {0}")]
    Roadmap(#[from] RoadmapGeometryError),
    /// A roadmap edge does not make a path.
    #[error("roadmap edge {edge} in the table: {problem}")]
    Edge {
        /// Edge index.
        edge: usize,
        /// What the path check said.
        problem: String,
    },
}

/// Where a robot moves, as the table describes it: its fixed path, or its
/// roadmap's edges. A place is `(path, arc length along it)`.
#[derive(Clone, Debug)]
pub(crate) struct Ground {
    paths: Vec<Path>,
    kind: GroundKind,
}

#[derive(Clone, Debug)]
enum GroundKind {
    Path { last: u32, per_stage: f64 },
    Roadmap(CellGraph),
}

impl Ground {
    pub fn new(
        meta: &TableMeta,
        roadmaps: Option<&[RoadmapGeometry]>,
        me: usize,
    ) -> Result<Ground, GroundError> {
        let rm = &meta.robots[me];
        match roadmaps {
            None => {
                let waypoints: Vec<Vec<f64>> = rm.path.iter().map(|w| w.to_vec()).collect();
                let path =
                    Path::from_waypoints(&waypoints).map_err(|(_, problem)| GroundError::Path { problem })?;
                Ok(Ground {
                    paths: vec![path],
                    kind: GroundKind::Path {
                        last: rm.cells - 1,
                        per_stage: rm.speed * meta.dt,
                    },
                })
            }
            Some(g) => {
                let geometry = g.get(me).ok_or(GroundError::NoRoadmap { robots: g.len() })?;
                let graph = CellGraph::from_geometry(geometry.clone(), rm.speed, meta.dt)?;
                let mut paths = Vec::with_capacity(graph.geometry.edges.len());
                for e in &graph.geometry.edges {
                    let w: Vec<Vec<f64>> = e.iter().map(|p| p.to_vec()).collect();
                    paths.push(
                        Path::from_waypoints(&w).map_err(|(_, problem)| GroundError::Edge {
                            edge: paths.len(),
                            problem,
                        })?,
                    );
                }
                Ok(Ground {
                    paths,
                    kind: GroundKind::Roadmap(graph),
                })
            }
        }
    }

    fn cells(&self) -> u32 {
        match &self.kind {
            GroundKind::Path { last, .. } => last + 1,
            GroundKind::Roadmap(g) => g.cells(),
        }
    }

    /// A place for a robot standing at `cell` (`None`: a roadmap node without edges).
    fn rest(&self, cell: u32) -> Option<(usize, f64)> {
        match &self.kind {
            GroundKind::Path { last, per_stage } => {
                Some((0, cell_arc(cell, *last, self.paths[0].length(), *per_stage)))
            }
            GroundKind::Roadmap(g) => g
                .geometry
                .steps_from(cell)
                .first()
                .map(|s| (s.edge as usize, s.from_arc)),
        }
    }

    /// The leg from `a` to its neighbour `b`: the path it runs along and its arcs.
    fn leg(&self, a: u32, b: u32) -> Option<(usize, f64, f64)> {
        match &self.kind {
            GroundKind::Path { .. } => {
                let (_, from) = self.rest(a)?;
                let (_, to) = self.rest(b)?;
                Some((0, from, to))
            }
            GroundKind::Roadmap(g) => {
                let k = g.step_between(a, b)?;
                let s = g.geometry.steps[k];
                Some((s.edge as usize, s.from_arc, s.to_arc))
            }
        }
    }

    /// The pose of a robot standing at `cell`.
    pub(crate) fn cell_pose(&self, cell: u32) -> Pose {
        self.pose(self.rest(cell), cell)
    }

    /// Where a robot seen at `(x, y)` is along the leg from cell `a` to cell
    /// `b` (its own cell when they are equal): the arc length of the nearest
    /// point of that stretch of its path or edge.
    pub(crate) fn arc_near(&self, a: u32, b: u32, x: f64, y: f64) -> f64 {
        let (k, lo, hi) = match (a == b).then(|| self.rest(a)).flatten() {
            Some((k, arc)) => (k, arc, arc),
            None => match self.leg(a, b).or_else(|| self.rest(a).map(|(k, s)| (k, s, s))) {
                Some(leg) => leg,
                None => return 0.0,
            },
        };
        self.paths[k].nearest_arc(x, y, lo.min(hi), lo.max(hi))
    }

    fn pose(&self, place: Option<(usize, f64)>, cell: u32) -> Pose {
        match (place, &self.kind) {
            (Some((k, arc)), _) => self.paths[k].pose_at(arc),
            (None, GroundKind::Roadmap(g)) => g.poses.get(cell as usize).copied().unwrap_or(Pose {
                x: 0.0,
                y: 0.0,
                theta: 0.0,
            }),
            (None, GroundKind::Path { .. }) => self.paths[0].pose_at(0.0),
        }
    }
}

/// A command being carried out.
#[derive(Clone, Copy, Debug)]
struct Motion {
    cmd: Command,
    started: Duration,
    path: usize,
    from_arc: f64,
    to_arc: f64,
    /// Seconds the move takes.
    travel: f64,
    /// Seconds the whole stage takes.
    stage: f64,
}

impl Motion {
    fn arc_at(&self, now: Duration) -> f64 {
        let t = now.saturating_sub(self.started).as_secs_f64();
        if self.travel <= 0.0 || t >= self.travel {
            self.to_arc
        } else {
            self.from_arc + (self.to_arc - self.from_arc) * (t / self.travel)
        }
    }

    fn end(&self) -> Duration {
        // A command's speed comes from another process: a tiny or absurd one
        // must not overflow the clock (the stage then never ends, and the
        // executor's silence deadline holds the fleet).
        let span = Duration::try_from_secs_f64(self.stage).unwrap_or(Duration::MAX);
        self.started.saturating_add(span)
    }
}

/// How a simulated robot misbehaves when told to.
#[derive(Clone, Debug, Default)]
pub struct Faults {
    /// `(stage, extra milliseconds)`: that stage takes this much longer, the
    /// first time it is executed.
    pub delays: Vec<(u64, u64)>,
    /// From this stage on the robot stops moving and reporting.
    pub stall: Option<u64>,
}

/// What the tracker machine asks its caller to do.
#[derive(Clone, Copy, Debug)]
pub enum TrackOutput {
    /// Send this progress report (and wake the executors).
    Progress(Progress),
    /// Send this pose telemetry.
    Pose(PoseReport),
    /// Log this.
    Note(TrackNote),
}

/// Where a restarted tracker's robot is: the last stage it finished, the
/// cell it is at (the cell it left, if it was halted between cells) and the
/// cell that stage began from (the executors read the joint state at a
/// boundary from it when this robot is a stage ahead).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Resume {
    /// Last stage finished.
    pub stage_done: u64,
    /// Cell.
    pub cell: u32,
    /// Cell the last stage finished began from.
    pub prev_cell: u32,
}

/// Something worth a log line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TrackNote {
    /// Restarted: the robot is where its journal says.
    Resuming {
        /// Cell it resumes at.
        cell: u32,
        /// The last stage it finished.
        stage_done: u64,
    },
    /// Halted between cells by HALT_NOW.
    HaltedNow {
        /// The stage interrupted.
        stage: u64,
        /// Where along its path.
        arc: f64,
    },
    /// Stalling, as told by the fault settings.
    Stalling {
        /// The stage it stalls at.
        stage: u64,
    },
    /// A MOVE to a cell that is not a neighbour (a valid table never sends one).
    NotANeighbour {
        /// The stage.
        stage: u64,
        /// The target.
        target: u32,
        /// Where the robot is.
        cell: u32,
    },
}

impl std::fmt::Display for TrackNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TrackNote::Resuming { cell, stage_done } => {
                write!(
                    f,
                    "resuming at cell {cell}, stage {stage_done} done (its journal)"
                )
            }
            TrackNote::HaltedNow { stage, arc } => write!(f, "halted now on stage {stage} at arc {arc:.3} m"),
            TrackNote::Stalling { stage } => write!(f, "stalling at stage {stage} (as told)"),
            TrackNote::NotANeighbour { stage, target, cell } => {
                write!(
                    f,
                    "stage {stage}: cell {target} is not next to cell {cell}; holding"
                )
            }
        }
    }
}

/// One simulated robot: its place, the command it carries out, its reports.
#[derive(Clone, Debug)]
pub struct TrackerMachine {
    me: u32,
    ground: Ground,
    last: u32,
    dt: f64,
    speed: f64,
    faults: Faults,
    stage_done: u64,
    cell: u32,
    prev_cell: u32,
    place: Option<(usize, f64)>,
    motion: Option<Motion>,
    stalled: bool,
    newest: Option<Command>,
    /// The newest HALT_NOW heard and not yet acted on: (stage, sent_ns).
    halt_now: Option<(u64, u64)>,
}

impl TrackerMachine {
    /// The tracker of robot `me` of a table (`meta`, and its roadmap section
    /// when it has one), with `faults`. `resume`: where a restarted
    /// tracker's robot is (its journal); the next command it carries out
    /// is the one for the stage after. Returns the machine after it has
    /// emitted its first progress report and pose.
    pub fn new(
        meta: &TableMeta,
        roadmaps: Option<&[RoadmapGeometry]>,
        me: usize,
        faults: Faults,
        resume: Option<Resume>,
        now: Clock,
        out: &mut impl FnMut(TrackOutput),
    ) -> Result<TrackerMachine, GroundError> {
        let ground = Ground::new(meta, roadmaps, me)?;
        let last = ground.cells() - 1;
        let start = roadmaps.and_then(|g| g.get(me)).map_or(0, |g| g.start);
        let mut m = TrackerMachine {
            me: me as u32,
            ground,
            last,
            dt: meta.dt,
            speed: meta.robots[me].speed,
            faults,
            stage_done: 0,
            cell: start,
            prev_cell: start,
            place: None,
            motion: None,
            stalled: false,
            newest: None,
            halt_now: None,
        };
        // A journal of another table (a cell past the last, a stage no run
        // reaches) is not this robot's: start afresh.
        if let Some(r) = resume
            .filter(|r| r.cell <= last && r.prev_cell <= last && r.stage_done <= crate::fleet::ipc::MAX_STAGE)
        {
            m.stage_done = r.stage_done;
            m.cell = r.cell;
            m.prev_cell = r.prev_cell;
            out(TrackOutput::Note(TrackNote::Resuming {
                cell: m.cell,
                stage_done: m.stage_done,
            }));
        }
        m.place = m.ground.rest(m.cell);
        m.report(progress_status::DONE, now, out);
        m.telemetry(m.stage_done, m.place, now, out);
        Ok(m)
    }

    /// The last stage finished.
    pub fn stage_done(&self) -> u64 {
        self.stage_done
    }

    /// The cell the robot is at (or left, while moving).
    pub fn cell(&self) -> u32 {
        self.cell
    }

    /// The robot's pose at `now`.
    pub fn pose(&self, now: Clock) -> Pose {
        let place = self
            .motion
            .filter(|m| m.path != usize::MAX)
            .map(|m| (m.path, m.arc_at(now.mono)));
        self.ground.pose(place.or(self.place), self.cell)
    }

    /// The faults still to come (a delay is used up when its stage starts).
    pub fn faults(&self) -> &Faults {
        &self.faults
    }

    /// Whether a command is being carried out.
    pub fn moving(&self) -> bool {
        self.motion.is_some()
    }

    /// A command from the executor; acted on at the next [`TrackerMachine::step`].
    pub fn command(&mut self, c: Command) {
        if c.robot != self.me || c.stage > crate::fleet::ipc::MAX_STAGE {
            // Another robot's command, or a stage no run reaches (a foreign
            // or buggy peer): never acted on.
            return;
        }
        if c.kind == command_kind::HALT_NOW {
            let heard = (c.stage, c.sent_ns);
            self.halt_now = Some(self.halt_now.map_or(heard, |h| h.max(heard)));
        } else if self.stage_done.checked_add(1) == Some(c.stage) {
            self.newest = Some(c);
        }
    }

    /// How long the caller may wait before the next step: until the current
    /// stage ends or the next telemetry tick, whichever is first.
    pub fn wait(&self, now: Clock, tick: Duration) -> Duration {
        match &self.motion {
            Some(m) => tick.min(m.end().saturating_sub(now.mono)),
            None => Duration::from_millis(500),
        }
    }

    /// Acts on the commands heard and the time: halts now, starts the
    /// stage's motion, sends telemetry, ends the stage when its time is up.
    pub fn step(&mut self, now: Clock, out: &mut impl FnMut(TrackOutput)) {
        let newest = self.newest.take();
        let halt_now = self.halt_now.take();
        if self.stalled {
            return;
        }
        // A HALT_NOW stops the stage it names (or an earlier one) if it was
        // sent after the command being carried out; a stale one (for a stage
        // already finished, or older than the command sent again) does not.
        if let Some((stage, sent_ns)) = halt_now {
            if let Some(m) = self
                .motion
                .filter(|m| m.cmd.stage <= stage && sent_ns >= m.cmd.sent_ns)
            {
                self.motion = None;
                let arc = m.arc_at(now.mono);
                self.place = Some((m.path, arc));
                out(TrackOutput::Note(TrackNote::HaltedNow {
                    stage: m.cmd.stage,
                    arc,
                }));
                self.report(progress_status::HALTED, now, out);
            }
        }
        if self.motion.is_none() {
            if let Some(c) = newest {
                if self.faults.stall.is_some_and(|s| c.stage >= s) {
                    out(TrackOutput::Note(TrackNote::Stalling { stage: c.stage }));
                    self.stalled = true;
                    return;
                }
                self.start(c, now, out);
            }
        }
        if let Some(m) = self.motion {
            let at = (m.path != usize::MAX).then(|| (m.path, m.arc_at(now.mono)));
            self.telemetry(m.cmd.stage, at.or(self.place), now, out);
            if now.mono >= m.end() {
                if m.path != usize::MAX {
                    self.place = Some((m.path, m.to_arc));
                }
                self.prev_cell = self.cell;
                if m.cmd.kind == command_kind::MOVE {
                    self.cell = m.cmd.target_cell.min(self.last);
                }
                self.stage_done = m.cmd.stage;
                self.motion = None;
                self.report(progress_status::DONE, now, out);
            }
        }
    }

    fn start(&mut self, c: Command, now: Clock, out: &mut impl FnMut(TrackOutput)) {
        // A delay applies once: a stage executed again (after a HALT_NOW, or
        // by a restarted tracker) runs at its normal pace.
        let mut extra = 0.0;
        self.faults.delays.retain(|&(s, ms)| {
            let now = s == c.stage;
            if now {
                extra += ms as f64 / 1000.0;
            }
            !now
        });
        // The leg this command asks for; a halt (or a target that is
        // not a neighbour, which a valid table never sends) stays put.
        let target = c.target_cell.min(self.last);
        let here = self.place.map_or(0.0, |p| p.1);
        let wants_move = c.kind == command_kind::MOVE && target != self.cell;
        let (path_k, from_arc, to_arc) =
            match wants_move.then(|| self.ground.leg(self.cell, target)).flatten() {
                Some(leg) => leg,
                None => {
                    if wants_move {
                        out(TrackOutput::Note(TrackNote::NotANeighbour {
                            stage: c.stage,
                            target,
                            cell: self.cell,
                        }));
                    }
                    (self.place.map_or(usize::MAX, |p| p.0), here, here)
                }
            };
        let dist = (to_arc - from_arc).abs();
        let speed = if c.speed.is_finite() && c.speed > 0.0 {
            c.speed
        } else {
            self.speed
        };
        let travel = dist / speed + if dist > 0.0 { extra } else { 0.0 };
        let stage = (self.dt + extra).max(travel);
        self.motion = Some(Motion {
            cmd: Command {
                target_cell: if dist > 0.0 { target } else { self.cell },
                ..c
            },
            started: now.mono,
            path: path_k,
            from_arc,
            to_arc,
            travel,
            stage,
        });
        self.report(progress_status::MOVING, now, out);
    }

    fn report(&self, status: u32, now: Clock, out: &mut impl FnMut(TrackOutput)) {
        let p = self.ground.pose(self.place, self.cell);
        out(TrackOutput::Progress(Progress {
            stage_done: self.stage_done,
            robot: self.me,
            cell: self.cell,
            prev_cell: self.prev_cell,
            status,
            arc: self.place.map_or(0.0, |p| p.1),
            x: p.x,
            y: p.y,
            theta: p.theta,
            sent_ns: now.wall_ns,
        }));
    }

    fn telemetry(
        &self,
        stage: u64,
        place: Option<(usize, f64)>,
        now: Clock,
        out: &mut impl FnMut(TrackOutput),
    ) {
        let p = self.ground.pose(place, self.cell);
        out(TrackOutput::Pose(PoseReport {
            stage,
            robot: self.me,
            reserved: 0,
            arc: place.map_or(0.0, |p| p.1),
            x: p.x,
            y: p.y,
            theta: p.theta,
            t_ns: now.wall_ns,
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fleet::stage::tests::table_bytes;
    use crate::table::TableView;

    fn at(ms: u64) -> Clock {
        Clock {
            mono: Duration::from_millis(ms),
            wall_ns: 1_000_000_000 + ms * 1_000_000,
        }
    }

    fn machine(
        view: &TableView<'_>,
        faults: Faults,
        last: Option<Resume>,
    ) -> (TrackerMachine, Vec<TrackOutput>) {
        let mut out = Vec::new();
        let m = TrackerMachine::new(view.meta(), view.roadmaps(), 0, faults, last, at(0), &mut |o| {
            out.push(o)
        })
        .expect("robot 0 has a usable path");
        (m, out)
    }

    fn progress(out: &[TrackOutput]) -> Vec<Progress> {
        out.iter()
            .filter_map(|o| match o {
                TrackOutput::Progress(p) => Some(*p),
                _ => None,
            })
            .collect()
    }

    fn step(m: &mut TrackerMachine, ms: u64) -> Vec<TrackOutput> {
        let mut out = Vec::new();
        m.step(at(ms), &mut |o| out.push(o));
        out
    }

    fn advance(stage: u64, from: u32, view: &TableView<'_>) -> Command {
        let [x, y, theta] = view.pose(0, from + 1);
        Command {
            stage,
            robot: 0,
            kind: command_kind::MOVE,
            from_cell: from,
            target_cell: from + 1,
            x,
            y,
            theta,
            speed: view.meta().robots[0].speed,
            dt: view.meta().dt,
            ..Command::default()
        }
    }

    #[test]
    fn a_new_tracker_reports_where_it_stands() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let (_, out) = machine(&view, Faults::default(), None);
        let p = progress(&out);
        assert_eq!(p.len(), 1);
        assert_eq!(
            (p[0].stage_done, p[0].cell, p[0].status),
            (0, 0, progress_status::DONE)
        );
        assert!(out.iter().any(|o| matches!(o, TrackOutput::Pose(_))));
    }

    #[test]
    fn a_move_takes_one_stage_at_the_robot_speed_and_ends_at_the_target() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let (mut m, _) = machine(&view, Faults::default(), None);
        m.command(advance(1, 0, &view));
        let started = progress(&step(&mut m, 0));
        assert_eq!(started[0].status, progress_status::MOVING);
        // r0 moves at 1 m/s along x for dt = 0.5 s: half-way at 0.25 s.
        assert!((m.pose(at(250)).x - 0.25).abs() < 1e-9, "{:?}", m.pose(at(250)));
        assert!(progress(&step(&mut m, 499)).is_empty(), "not done before dt");
        let end = progress(&step(&mut m, 500));
        assert_eq!(end.len(), 1);
        assert_eq!(
            (end[0].stage_done, end[0].cell, end[0].prev_cell, end[0].status),
            (1, 1, 0, progress_status::DONE)
        );
        let [x, y, _] = view.pose(0, 1);
        assert!((end[0].x - x).abs() < 1e-9 && (end[0].y - y).abs() < 1e-9);
    }

    #[test]
    fn a_delay_lengthens_its_stage_by_that_much() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let faults = Faults {
            delays: vec![(1, 300)],
            stall: None,
        };
        let (mut m, _) = machine(&view, faults, None);
        m.command(advance(1, 0, &view));
        step(&mut m, 0);
        assert!(progress(&step(&mut m, 700)).is_empty(), "0.5 s + 0.3 s late");
        assert_eq!(progress(&step(&mut m, 800))[0].stage_done, 1);
    }

    #[test]
    fn halt_now_stops_the_robot_between_cells() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let (mut m, _) = machine(&view, Faults::default(), None);
        m.command(advance(1, 0, &view));
        step(&mut m, 0);
        m.command(Command {
            kind: command_kind::HALT_NOW,
            ..advance(1, 0, &view)
        });
        let out = step(&mut m, 200);
        let p = progress(&out);
        assert_eq!(
            (p[0].status, p[0].stage_done, p[0].cell),
            (progress_status::HALTED, 0, 0)
        );
        assert!((p[0].arc - 0.2).abs() < 1e-9, "halted 0.2 m along: {}", p[0].arc);
        assert!(!m.moving());
        assert!(progress(&step(&mut m, 900)).is_empty(), "it stays halted");
    }

    #[test]
    fn a_stale_halt_now_does_not_stop_the_next_stage() {
        // Found by the soak: a HALT_NOW for stage 1 that arrives late, after
        // stage 2 began, stopped stage 2, and the fleet waited for ever.
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let (mut m, _) = machine(&view, Faults::default(), None);
        m.command(advance(1, 0, &view));
        step(&mut m, 0);
        step(&mut m, 500);
        m.command(advance(2, 1, &view));
        step(&mut m, 510);
        m.command(Command {
            kind: command_kind::HALT_NOW,
            ..advance(1, 0, &view)
        });
        let out = step(&mut m, 600);
        assert!(progress(&out).is_empty(), "stage 2 goes on: {out:?}");
        assert!(m.moving());
        assert_eq!(progress(&step(&mut m, 1010))[0].stage_done, 2);
    }

    #[test]
    fn a_duplicate_halt_now_older_than_the_stage_sent_again_is_ignored() {
        // Found by the soak: a copy of the HALT_NOW that arrived after the
        // executor sent the stage again halted it a second time.
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let (mut m, _) = machine(&view, Faults::default(), None);
        let first = Command {
            sent_ns: 10,
            ..advance(1, 0, &view)
        };
        let halt = Command {
            kind: command_kind::HALT_NOW,
            sent_ns: 20,
            ..first
        };
        m.command(first);
        step(&mut m, 0);
        m.command(halt);
        assert_eq!(progress(&step(&mut m, 100))[0].status, progress_status::HALTED);
        m.command(Command { sent_ns: 30, ..first });
        step(&mut m, 110);
        m.command(halt);
        assert!(progress(&step(&mut m, 120)).is_empty(), "the old halt is ignored");
        assert!(m.moving());
    }

    #[test]
    fn an_absurd_commanded_speed_neither_panics_nor_ends_the_stage() {
        // Found by the `messages` fuzz target: a speed of 1e-300 m/s made the
        // stage's end overflow the clock.
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        for speed in [1e-300, f64::NAN, f64::INFINITY, -1.0] {
            let (mut m, _) = machine(&view, Faults::default(), None);
            m.command(Command {
                speed,
                ..advance(1, 0, &view)
            });
            step(&mut m, 0);
            let _ = m.wait(at(1), Duration::from_millis(20));
            let done = progress(&step(&mut m, 10_000));
            assert!(
                speed == 1e-300 || done.len() == 1,
                "speed {speed}: the table's own speed is used"
            );
        }
    }

    #[test]
    fn a_delay_applies_to_the_first_execution_of_its_stage_only() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let faults = Faults {
            delays: vec![(1, 3000)],
            stall: None,
        };
        let (mut m, _) = machine(&view, faults, None);
        m.command(advance(1, 0, &view));
        step(&mut m, 0);
        m.command(Command {
            kind: command_kind::HALT_NOW,
            ..advance(1, 0, &view)
        });
        step(&mut m, 100);
        // Sent again after the halt: it runs at the normal pace.
        m.command(advance(1, 0, &view));
        step(&mut m, 200);
        assert_eq!(progress(&step(&mut m, 700))[0].stage_done, 1);
    }

    #[test]
    fn a_restarted_tracker_resumes_where_its_journal_says_and_waits_for_the_next_stage() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let resume = Resume {
            stage_done: 2,
            cell: 2,
            prev_cell: 1,
        };
        let (mut m, out) = machine(&view, Faults::default(), Some(resume));
        assert!(out.iter().any(|o| matches!(
            o,
            TrackOutput::Note(TrackNote::Resuming {
                cell: 2,
                stage_done: 2
            })
        )));
        let first = progress(&out);
        assert_eq!(
            (first[0].stage_done, first[0].cell, first[0].prev_cell),
            (2, 2, 1),
            "{first:?}"
        );
        assert_eq!((m.stage_done(), m.cell()), (2, 2));
        // The command history still holds stage 2's command (done): ignored.
        m.command(advance(2, 1, &view));
        assert!(progress(&step(&mut m, 0)).is_empty());
        assert!(!m.moving());
        m.command(advance(3, 2, &view));
        assert_eq!(progress(&step(&mut m, 10))[0].status, progress_status::MOVING);
        assert_eq!(progress(&step(&mut m, 510))[0].stage_done, 3);
        assert_eq!(m.cell(), 3);
    }

    #[test]
    fn a_journal_of_another_table_is_ignored() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let far = Resume {
            stage_done: 2,
            cell: 10_000,
            prev_cell: 1,
        };
        let (m, out) = machine(&view, Faults::default(), Some(far));
        assert!(!out
            .iter()
            .any(|o| matches!(o, TrackOutput::Note(TrackNote::Resuming { .. }))));
        assert_eq!((m.stage_done(), m.cell()), (0, 0));
    }

    #[test]
    fn a_command_for_another_stage_is_ignored() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let (mut m, _) = machine(&view, Faults::default(), None);
        m.command(advance(5, 0, &view));
        assert!(progress(&step(&mut m, 0)).is_empty());
        assert!(!m.moving());
    }

    #[test]
    fn a_stalled_tracker_stops_reporting() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).expect("table");
        let faults = Faults {
            delays: Vec::new(),
            stall: Some(2),
        };
        let (mut m, _) = machine(&view, faults, None);
        m.command(advance(1, 0, &view));
        step(&mut m, 0);
        assert_eq!(progress(&step(&mut m, 500))[0].stage_done, 1);
        m.command(advance(2, 1, &view));
        let out = step(&mut m, 510);
        assert!(out
            .iter()
            .any(|o| matches!(o, TrackOutput::Note(TrackNote::Stalling { stage: 2 }))));
        m.command(advance(2, 1, &view));
        assert!(step(&mut m, 5000).is_empty(), "nothing more, ever");
    }
}
