//! The simulated tracker: a robot's motion controller for demos and tests.
//! It moves its robot along its path, or along its roadmap's edges, in real
//! time at the commanded speed,
//! reports pose telemetry while moving and progress at the end of every
//! stage, and can be told to be late on a stage or to stall.
//!
//! A real robot's tracker speaks the same two message types: [`Command`] in,
//! [`Progress`] (and optionally [`PoseReport`]) out.

use std::time::{Duration, Instant};

use crate::fleet::ipc::{
    self, command_kind, control_kind, progress_status, Command, IpcError, PoseReport, Progress, Receiver,
    Sender, TableReceiver, Wakeup,
};
use crate::model::cells::cell_arc;
use crate::model::cells::CellGraph;
use crate::model::geometry::{Path, Pose};
use crate::table::TableMeta;

/// How a simulated tracker is started.
#[derive(Clone, Debug, Default)]
pub struct TrackOptions {
    /// Fleet name.
    pub fleet: String,
    /// Robot name.
    pub robot: String,
    /// `(stage, extra milliseconds)`: that stage takes this much longer.
    pub delays: Vec<(u64, u64)>,
    /// From this stage on the robot stops moving and reporting.
    pub stall: Option<u64>,
    /// Pose telemetry rate while moving.
    pub pose_hz: f64,
}

/// Why a tracker could not run.
#[derive(Debug, thiserror::Error)]
pub enum TrackerError {
    /// Shared-memory failure.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The robot is not in the table, or its path there is unusable.
    #[error("{0}")]
    Robot(String),
}

/// Where a robot moves, as the table describes it: its fixed path, or its
/// roadmap's edges. A place is `(path, arc length along it)`.
struct Ground {
    paths: Vec<Path>,
    kind: GroundKind,
}

enum GroundKind {
    Path { last: u32, per_stage: f64 },
    Roadmap(CellGraph),
}

impl Ground {
    fn new(
        meta: &TableMeta,
        roadmaps: Option<&[crate::model::cells::RoadmapGeometry]>,
        me: usize,
    ) -> Result<Ground, String> {
        let rm = &meta.robots[me];
        match roadmaps {
            None => {
                let waypoints: Vec<Vec<f64>> = rm.path.iter().map(|w| w.to_vec()).collect();
                let path =
                    Path::from_waypoints(&waypoints).map_err(|(_, e)| format!("path in the table: {e}"))?;
                Ok(Ground {
                    paths: vec![path],
                    kind: GroundKind::Path {
                        last: rm.cells - 1,
                        per_stage: rm.speed * meta.dt,
                    },
                })
            }
            Some(g) => {
                let graph = CellGraph::from_geometry(g[me].clone(), rm.speed, meta.dt)
                    .map_err(|e| format!("roadmap in the table: {e}"))?;
                let mut paths = Vec::with_capacity(graph.geometry.edges.len());
                for e in &graph.geometry.edges {
                    let w: Vec<Vec<f64>> = e.iter().map(|p| p.to_vec()).collect();
                    paths.push(
                        Path::from_waypoints(&w)
                            .map_err(|(_, e)| format!("roadmap edge in the table: {e}"))?,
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

struct Motion {
    cmd: Command,
    started: Instant,
    path: usize,
    from_arc: f64,
    to_arc: f64,
    /// Seconds the move takes.
    travel: f64,
    /// Seconds the whole stage takes.
    stage: f64,
}

fn say(robot: &str, msg: std::fmt::Arguments<'_>) {
    eprintln!("paracord track-sim {robot}: {msg}");
}

/// Runs the simulated tracker until STOP or a termination signal.
pub fn run(opts: &TrackOptions) -> Result<(), TrackerError> {
    ipc::check_fleet_name(&opts.fleet).map_err(TrackerError::Robot)?;
    let node = ipc::node(&opts.fleet, &format!("track.{}", opts.robot))?;
    let wake = Wakeup::new(&node, &opts.fleet)?;
    let tables = TableReceiver::new(&node, &opts.fleet)?;
    let control = Receiver::new(ipc::control_service(&node, &opts.fleet)?, "control")?;
    // The robot's geometry, from the table.
    let mut told = Duration::from_secs(2);
    let mut stop = false;
    let table = tables.wait_for(&wake, |waited, _| {
        if waited >= told {
            say(
                &opts.robot,
                format_args!("waiting for the table of fleet {:?}", opts.fleet),
            );
            told = waited + Duration::from_secs(10);
        }
        control.drain(|c| stop |= c.kind == control_kind::STOP)?;
        Ok::<_, IpcError>(stop)
    })?;
    let Some(table) = table else { return Ok(()) };
    let meta = table.layout().meta().clone();
    let roadmaps: Option<Vec<crate::model::cells::RoadmapGeometry>> =
        table.layout().roadmaps().map(|r| r.to_vec());
    drop(table);
    let me = meta
        .robots
        .iter()
        .position(|r| r.name == opts.robot)
        .ok_or_else(|| TrackerError::Robot(format!("robot {:?} is not in the fleet's table", opts.robot)))?;
    let rm = &meta.robots[me];
    let ground = Ground::new(&meta, roadmaps.as_deref(), me)
        .map_err(|e| TrackerError::Robot(format!("robot {:?}: {e}", opts.robot)))?;
    let last = ground.cells() - 1;

    let commands = Receiver::new(ipc::command_service(&node, &opts.fleet, &opts.robot)?, "command")?;
    let progress = Sender::new(
        ipc::progress_service(&node, &opts.fleet, &opts.robot)?,
        "progress",
    )?;
    let poses = Sender::new(ipc::pose_service(&node, &opts.fleet, &opts.robot)?, "pose")?;
    wake.notify(ipc::EV_HELLO)?;

    // Where the robot is. A restarted tracker resumes from its last command:
    // at that command's start cell, about to execute it again.
    let mut stage_done = 0u64;
    let mut cell = roadmaps.as_ref().map_or(0, |g| g[me].start);
    let mut prev_cell = cell;
    let settle = Instant::now() + Duration::from_millis(300);
    let mut pending: Option<Command> = None;
    loop {
        commands.drain(|c| {
            if pending.is_none_or(|p| c.stage >= p.stage) {
                pending = Some(c);
            }
        })?;
        if Instant::now() > settle {
            break;
        }
        if wake.wait(Duration::from_millis(50))?.signal {
            return Ok(());
        }
    }
    // The command to execute first: the last one sent, when resuming.
    let mut resume: Option<Command> = None;
    if let Some(c) = pending {
        stage_done = c.stage.saturating_sub(1);
        cell = c.from_cell.min(last);
        prev_cell = cell;
        // A HALT_NOW (its executor gave up waiting) only says where the robot
        // was; the executor sends the stage again once it hears from us.
        resume = (c.kind != command_kind::HALT_NOW).then_some(c);
        say(
            &opts.robot,
            format_args!(
                "resuming at cell {cell}, executing stage {} again (the last command)",
                c.stage
            ),
        );
    }
    let mut place = ground.rest(cell);
    let report = |stage_done: u64,
                  cell: u32,
                  prev: u32,
                  status: u32,
                  place: Option<(usize, f64)>|
     -> Result<(), IpcError> {
        let p = ground.pose(place, cell);
        progress.send(Progress {
            stage_done,
            robot: me as u32,
            cell,
            prev_cell: prev,
            status,
            arc: place.map_or(0.0, |p| p.1),
            x: p.x,
            y: p.y,
            theta: p.theta,
            sent_ns: ipc::now_ns(),
        })?;
        wake.notify(ipc::EV_PROGRESS)
    };
    let telemetry = |stage: u64, cell: u32, place: Option<(usize, f64)>| -> Result<(), IpcError> {
        let p = ground.pose(place, cell);
        poses.send(PoseReport {
            stage,
            robot: me as u32,
            reserved: 0,
            arc: place.map_or(0.0, |p| p.1),
            x: p.x,
            y: p.y,
            theta: p.theta,
            t_ns: ipc::now_ns(),
        })
    };
    report(stage_done, cell, prev_cell, progress_status::DONE, place)?;
    telemetry(stage_done, cell, place)?;

    let tick = Duration::from_secs_f64(1.0 / opts.pose_hz.clamp(1.0, 1000.0));
    let mut motion: Option<Motion> = None;
    let mut stalled = false;
    loop {
        let timeout = match &motion {
            Some(m) => {
                let end = m.started + Duration::from_secs_f64(m.stage);
                tick.min(end.saturating_duration_since(Instant::now()))
            }
            None => Duration::from_millis(500),
        };
        let woke = wake.wait(timeout)?;
        if woke.signal {
            say(
                &opts.robot,
                format_args!("signal received; robot halted, exiting"),
            );
            return Ok(());
        }
        if woke.hello {
            progress.update_connections()?;
        }
        let mut stop = false;
        control.drain(|c| stop |= c.kind == control_kind::STOP)?;
        if stop {
            return Ok(());
        }
        let mut newest: Option<Command> = resume.take();
        let mut halt_now = false;
        commands.drain(|c| {
            if c.kind == command_kind::HALT_NOW {
                halt_now = true;
            } else if c.stage == stage_done + 1 {
                newest = Some(c);
            }
        })?;
        if stalled {
            continue;
        }
        if halt_now {
            if let Some(m) = motion.take() {
                let arc = current_arc(&m);
                place = Some((m.path, arc));
                say(
                    &opts.robot,
                    format_args!("halted now on stage {} at arc {:.3} m", m.cmd.stage, arc),
                );
                report(stage_done, cell, prev_cell, progress_status::HALTED, place)?;
            }
        }
        if motion.is_none() {
            if let Some(c) = newest {
                if opts.stall.is_some_and(|s| c.stage >= s) {
                    say(
                        &opts.robot,
                        format_args!("stalling at stage {} (as told)", c.stage),
                    );
                    stalled = true;
                    continue;
                }
                let extra = opts
                    .delays
                    .iter()
                    .filter(|(s, _)| *s == c.stage)
                    .map(|(_, ms)| *ms as f64 / 1000.0)
                    .sum::<f64>();
                // The leg this command asks for; a halt (or a target that is
                // not a neighbour, which a valid table never sends) stays put.
                let target = c.target_cell.min(last);
                let here = place.map_or(0.0, |p| p.1);
                let (path_k, from_arc, to_arc) = match (c.kind == command_kind::MOVE && target != cell)
                    .then(|| ground.leg(cell, target))
                    .flatten()
                {
                    Some(leg) => leg,
                    None => {
                        if c.kind == command_kind::MOVE && target != cell {
                            say(
                                &opts.robot,
                                format_args!(
                                    "stage {}: cell {target} is not next to cell {cell}; holding",
                                    c.stage
                                ),
                            );
                        }
                        (place.map_or(usize::MAX, |p| p.0), here, here)
                    }
                };
                let dist = (to_arc - from_arc).abs();
                let speed = if c.speed > 0.0 { c.speed } else { rm.speed };
                let travel = dist / speed + if dist > 0.0 { extra } else { 0.0 };
                let stage = (meta.dt + extra).max(travel);
                motion = Some(Motion {
                    cmd: Command {
                        target_cell: if dist > 0.0 { target } else { cell },
                        ..c
                    },
                    started: Instant::now(),
                    path: path_k,
                    from_arc,
                    to_arc,
                    travel,
                    stage,
                });
                report(stage_done, cell, prev_cell, progress_status::MOVING, place)?;
            }
        }
        if let Some(m) = &motion {
            let now = (m.path != usize::MAX).then(|| (m.path, current_arc(m)));
            telemetry(m.cmd.stage, cell, now.or(place))?;
            if m.started.elapsed().as_secs_f64() >= m.stage {
                if m.path != usize::MAX {
                    place = Some((m.path, m.to_arc));
                }
                prev_cell = cell;
                if m.cmd.kind == command_kind::MOVE {
                    cell = m.cmd.target_cell.min(last);
                }
                stage_done = m.cmd.stage;
                motion = None;
                report(stage_done, cell, prev_cell, progress_status::DONE, place)?;
            }
        }
    }
}

fn current_arc(m: &Motion) -> f64 {
    let t = m.started.elapsed().as_secs_f64();
    if m.travel <= 0.0 || t >= m.travel {
        m.to_arc
    } else {
        m.from_arc + (m.to_arc - m.from_arc) * (t / m.travel)
    }
}
