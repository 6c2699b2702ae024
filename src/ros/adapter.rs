//! The ROS 2 tracker adapter as a pure state machine: the executor's
//! commands and the robot's odometry in; hold, goal and plan for the robot's
//! own stack, and the fleet's progress and pose telemetry, out. It reads no
//! clock and does no I/O; [`crate::ros::tracker`] is the process loop
//! around it.
//!
//! The rules (docs/reference.md, "On a ROS 2 robot"):
//! - **Hold first.** The robot holds (`hold` true) until its first MOVE, on
//!   every HALT or HALT_NOW, and after STOP; a HALT_NOW sets hold before
//!   anything else is sent.
//! - **A MOVE** sends the target pose of the stage as the goal, then lifts
//!   the hold; the stage ends when odometry puts the robot within the
//!   tolerance of the target. A HALT holds and ends its stage at once.
//! - **Start.** Nothing is reported until odometry arrives; the robot's first
//!   pose must be within the start tolerance of its start cell, or the
//!   adapter refuses to start ([`AdapterRefusal`]).
//! - **Bad odometry** (another frame, a non-finite value) is logged and
//!   ignored; odometry that stops is logged, and the executor's silence
//!   deadline holds the fleet. A HALT_NOW that finds the odometry stale is
//!   reported (HALTED) only when odometry is back, so the robot holds
//!   meanwhile (reporting it would get the stage sent again at once).

use std::time::Duration;

use crate::fleet::ipc::{command_kind, progress_status, Command, PoseReport, Progress, MAX_STAGE};
use crate::fleet::motion::{Ground, GroundError};
use crate::fleet::stage::Clock;
use crate::model::cells::RoadmapGeometry;
use crate::table::{select, TableLookupError, TableMeta, TableView};

/// How the adapter judges the robot's odometry.
#[derive(Clone, Debug, PartialEq)]
pub struct AdapterSettings {
    /// The frame odometry must be in (and goals are sent in).
    pub frame: String,
    /// Metres from a stage's target that count as there.
    pub tolerance: f64,
    /// Metres from its start cell the robot may be when the fleet starts.
    pub start_tolerance: f64,
    /// Odometry older than this is reported as stopped.
    pub odom_timeout: Duration,
}

impl Default for AdapterSettings {
    fn default() -> AdapterSettings {
        AdapterSettings {
            frame: "map".to_string(),
            tolerance: 0.05,
            start_tolerance: 0.25,
            odom_timeout: Duration::from_secs(1),
        }
    }
}

/// One odometry (or pose) sample, as the robot's stack sent it.
#[derive(Clone, Debug, PartialEq)]
pub struct Odom {
    /// `header.frame_id`.
    pub frame_id: String,
    /// Metres.
    pub x: f64,
    /// Metres.
    pub y: f64,
    /// Heading, radians.
    pub theta: f64,
}

impl Odom {
    /// The planar part of a ROS pose, in `frame_id`.
    pub fn at(pose: &crate::ros::msg::Pose, frame_id: String) -> Odom {
        Odom {
            frame_id,
            x: pose.position.x,
            y: pose.position.y,
            theta: pose.orientation.yaw(),
        }
    }
}

/// What the adapter asks its caller to do.
#[derive(Clone, Debug)]
pub enum RosOutput {
    /// Publish this on the hold topic.
    Hold(bool),
    /// Publish this pose (in the settings' frame) on the goal topic.
    Goal([f64; 3]),
    /// The plan changed (first command, new weights or table version):
    /// publish the route from `state` under these.
    Plan {
        /// Joint state the decision was made at.
        state: u64,
        /// Table version.
        table_version: u64,
        /// Weights in force (0 = the table's).
        weights_seq: u64,
    },
    /// Send this progress report to the fleet.
    Progress(Progress),
    /// Send this pose telemetry to the fleet.
    Pose(PoseReport),
    /// Log this.
    Note(RosNote),
}

/// Something worth a log line.
#[derive(Clone, Debug, PartialEq)]
pub enum RosNote {
    /// At its start cell; stage 0 reported.
    Placed {
        /// Metres from the start cell.
        distance: f64,
    },
    /// Odometry in a frame other than the settings' (ignored).
    WrongFrame {
        /// The frame it came in.
        got: String,
        /// The frame expected.
        want: String,
    },
    /// Odometry with a NaN or infinite value (ignored).
    NotFinite {
        /// `[x, y, theta]` as received.
        pose: [f64; 3],
    },
    /// No odometry for longer than the timeout.
    OdometryStopped {
        /// Seconds since the last usable sample (or since start).
        silent: f64,
    },
    /// Usable odometry again after a stop.
    OdometryBack,
    /// Stage reached.
    Reached {
        /// The stage.
        stage: u64,
        /// Metres from its target.
        distance: f64,
    },
    /// Halted by HALT_NOW during a stage.
    HaltedNow {
        /// The stage.
        stage: u64,
    },
}

impl std::fmt::Display for RosNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RosNote::Placed { distance } => write!(
                f,
                "odometry puts the robot {distance:.3} m from its start cell: stage 0 reported"
            ),
            RosNote::WrongFrame { got, want } => write!(
                f,
                "odometry in frame {got:?}, expected {want:?} (--frame): ignored until it is in {want:?}"
            ),
            RosNote::NotFinite { pose } => write!(
                f,
                "odometry with a non-finite value (x {}, y {}, heading {}): ignored",
                pose[0], pose[1], pose[2]
            ),
            RosNote::OdometryStopped { silent } => write!(
                f,
                "no usable odometry for {silent:.1} s: the stage cannot end, and the executor's silence deadline holds the fleet"
            ),
            RosNote::OdometryBack => write!(f, "odometry is back"),
            RosNote::Reached { stage, distance } => {
                write!(f, "stage {stage}: target reached ({distance:.3} m off)")
            }
            RosNote::HaltedNow { stage } => write!(f, "stage {stage}: halted now (hold set)"),
        }
    }
}

/// Why the adapter will not start its robot.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AdapterRefusal {
    /// The robot is not where the plan starts it.
    #[error(
        "the robot is {distance:.3} m from its start cell {cell} at ({:.3}, {:.3}): odometry puts it at ({:.3}, {:.3}), more than --start-tolerance {limit} m; move it there and start again",
        expected[0], expected[1], seen[0], seen[1]
    )]
    FarFromStart {
        /// Metres.
        distance: f64,
        /// The start cell.
        cell: u32,
        /// Where the start cell is.
        expected: [f64; 2],
        /// Where odometry says the robot is.
        seen: [f64; 2],
        /// The start tolerance.
        limit: f64,
    },
}

/// One robot's adapter: what it was told, where its robot is, what it said.
#[derive(Clone, Debug)]
pub struct AdapterMachine {
    me: u32,
    ground: Ground,
    last: u32,
    settings: AdapterSettings,
    started: bool,
    stage_done: u64,
    cell: u32,
    prev_cell: u32,
    /// The MOVE being carried out.
    current: Option<Command>,
    hold: bool,
    goal: Option<[f64; 3]>,
    /// Newest usable odometry: (when, `[x, y, theta]`).
    odom: Option<(Duration, [f64; 3])>,
    since: Duration,
    stopped_noted: bool,
    frame_noted: Option<String>,
    finite_noted: bool,
    plan_key: Option<(u64, u64)>,
    /// Halted by HALT_NOW with stale odometry: HALTED is reported when
    /// odometry is back.
    halted_unreported: bool,
}

impl AdapterMachine {
    /// The adapter of robot `me` of a table (`meta`, and its roadmap
    /// section when it has one). Returns it after it has asked for hold.
    pub fn new(
        meta: &TableMeta,
        roadmaps: Option<&[RoadmapGeometry]>,
        me: usize,
        settings: AdapterSettings,
        now: Clock,
        out: &mut impl FnMut(RosOutput),
    ) -> Result<AdapterMachine, GroundError> {
        let ground = Ground::new(meta, roadmaps, me)?;
        let start = roadmaps.and_then(|g| g.get(me)).map_or(0, |g| g.start);
        let m = AdapterMachine {
            me: me as u32,
            last: meta.robots[me].cells.saturating_sub(1),
            ground,
            settings,
            started: false,
            stage_done: 0,
            cell: start,
            prev_cell: start,
            current: None,
            hold: true,
            goal: None,
            odom: None,
            since: now.mono,
            stopped_noted: false,
            frame_noted: None,
            finite_noted: false,
            plan_key: None,
            halted_unreported: false,
        };
        out(RosOutput::Hold(true));
        Ok(m)
    }

    /// Whether the robot must hold now.
    pub fn hold(&self) -> bool {
        self.hold
    }

    /// The goal in force (the target of the current or last MOVE).
    pub fn goal(&self) -> Option<[f64; 3]> {
        self.goal
    }

    /// Whether stage 0 has been reported (the robot was found at its start).
    pub fn started(&self) -> bool {
        self.started
    }

    /// The last stage finished.
    pub fn stage_done(&self) -> u64 {
        self.stage_done
    }

    /// The cell the robot is at (or left, while moving).
    pub fn cell(&self) -> u32 {
        self.cell
    }

    /// How long the caller may wait before the next [`AdapterMachine::tick`].
    pub fn wait(&self, now: Clock) -> Duration {
        let last = self.odom.map_or(self.since, |(t, _)| t);
        (last + self.settings.odom_timeout)
            .saturating_sub(now.mono)
            .max(Duration::from_millis(10))
    }

    /// An odometry sample. Refuses to start a robot that is far from its
    /// start cell.
    pub fn odometry(
        &mut self,
        o: &Odom,
        now: Clock,
        out: &mut impl FnMut(RosOutput),
    ) -> Result<(), AdapterRefusal> {
        if o.frame_id != self.settings.frame {
            if self.frame_noted.as_deref() != Some(&o.frame_id) {
                out(RosOutput::Note(RosNote::WrongFrame {
                    got: o.frame_id.clone(),
                    want: self.settings.frame.clone(),
                }));
                self.frame_noted = Some(o.frame_id.clone());
            }
            return Ok(());
        }
        let pose = [o.x, o.y, o.theta];
        if pose.iter().any(|v| !v.is_finite()) {
            if !self.finite_noted {
                out(RosOutput::Note(RosNote::NotFinite { pose }));
                self.finite_noted = true;
            }
            return Ok(());
        }
        self.frame_noted = None;
        self.finite_noted = false;
        self.odom = Some((now.mono, pose));
        if self.stopped_noted {
            self.stopped_noted = false;
            out(RosOutput::Note(RosNote::OdometryBack));
        }
        if std::mem::take(&mut self.halted_unreported) {
            self.report(progress_status::HALTED, now, out);
        }
        if !self.started {
            let at = self.ground.cell_pose(self.cell);
            let distance = (o.x - at.x).hypot(o.y - at.y);
            if distance > self.settings.start_tolerance {
                return Err(AdapterRefusal::FarFromStart {
                    distance,
                    cell: self.cell,
                    expected: [at.x, at.y],
                    seen: [o.x, o.y],
                    limit: self.settings.start_tolerance,
                });
            }
            self.started = true;
            out(RosOutput::Note(RosNote::Placed { distance }));
            self.report(progress_status::DONE, now, out);
        }
        let stage = self.current.map_or(self.stage_done, |c| c.stage);
        out(RosOutput::Pose(PoseReport {
            stage,
            robot: self.me,
            reserved: 0,
            arc: self.arc(),
            x: o.x,
            y: o.y,
            theta: o.theta,
            t_ns: now.wall_ns,
        }));
        if let (Some(c), Some(goal)) = (self.current, self.goal) {
            let distance = (o.x - goal[0]).hypot(o.y - goal[1]);
            if distance <= self.settings.tolerance {
                out(RosOutput::Note(RosNote::Reached {
                    stage: c.stage,
                    distance,
                }));
                self.finish(c, now, out);
            }
        }
        Ok(())
    }

    /// A command from the executor.
    pub fn command(&mut self, c: Command, now: Clock, out: &mut impl FnMut(RosOutput)) {
        if c.robot != self.me || c.stage > MAX_STAGE {
            return; // another robot's, or a stage no run reaches
        }
        if c.kind == command_kind::HALT_NOW {
            self.set_hold(true, out);
            // It stops the stage it names (or an earlier one) if sent after
            // the command being carried out; a stale one changes nothing else.
            if let Some(cur) = self
                .current
                .filter(|m| m.stage <= c.stage && c.sent_ns >= m.sent_ns)
            {
                self.current = None;
                out(RosOutput::Note(RosNote::HaltedNow { stage: cur.stage }));
                // Reporting HALTED gets the stage sent again, which lifts the
                // hold: with no fresh odometry (the usual reason for a
                // HALT_NOW here) the robot holds until odometry is back.
                if self.fresh(now) {
                    self.report(progress_status::HALTED, now, out);
                } else {
                    self.halted_unreported = true;
                }
            }
            return;
        }
        if !self.started || self.stage_done.checked_add(1) != Some(c.stage) {
            return; // stale, early, or for a robot not yet placed
        }
        if self.current.is_some_and(|m| m.stage == c.stage) {
            return; // the same command again: already being carried out
        }
        let key = (c.table_version, c.weights_seq);
        if self.plan_key != Some(key) {
            self.plan_key = Some(key);
            out(RosOutput::Plan {
                state: c.state,
                table_version: c.table_version,
                weights_seq: c.weights_seq,
            });
        }
        let target = c.target_cell.min(self.last);
        if c.kind == command_kind::MOVE && target != self.cell {
            let p = self.ground.cell_pose(target);
            let goal = [p.x, p.y, p.theta];
            self.goal = Some(goal);
            out(RosOutput::Goal(goal));
            self.set_hold(false, out);
            self.current = Some(Command {
                target_cell: target,
                ..c
            });
            self.report(progress_status::MOVING, now, out);
            // Already there (a cell shorter than the tolerance): done.
            if let Some((_, at)) = self.odom {
                if (at[0] - goal[0]).hypot(at[1] - goal[1]) <= self.settings.tolerance {
                    self.finish(self.current.expect("set above"), now, out);
                }
            }
        } else {
            // A halt: the robot stays at its cell for the stage.
            self.set_hold(true, out);
            self.finish(
                Command {
                    target_cell: self.cell,
                    ..c
                },
                now,
                out,
            );
        }
    }

    /// STOP: hold for good.
    pub fn stop(&mut self, out: &mut impl FnMut(RosOutput)) {
        self.current = None;
        self.set_hold(true, out);
    }

    /// The passing of time: notes odometry that has stopped.
    pub fn tick(&mut self, now: Clock, out: &mut impl FnMut(RosOutput)) {
        let last = self.odom.map_or(self.since, |(t, _)| t);
        let silent = now.mono.saturating_sub(last);
        if !self.stopped_noted && silent > self.settings.odom_timeout {
            self.stopped_noted = true;
            out(RosOutput::Note(RosNote::OdometryStopped {
                silent: silent.as_secs_f64(),
            }));
        }
    }

    /// Whether the newest usable odometry is within the timeout.
    fn fresh(&self, now: Clock) -> bool {
        self.odom
            .is_some_and(|(t, _)| now.mono.saturating_sub(t) <= self.settings.odom_timeout)
    }

    fn set_hold(&mut self, hold: bool, out: &mut impl FnMut(RosOutput)) {
        self.hold = hold;
        out(RosOutput::Hold(hold));
    }

    fn finish(&mut self, c: Command, now: Clock, out: &mut impl FnMut(RosOutput)) {
        self.prev_cell = self.cell;
        self.cell = c.target_cell;
        self.stage_done = c.stage;
        self.current = None;
        self.report(progress_status::DONE, now, out);
    }

    fn arc(&self) -> f64 {
        let Some((_, at)) = self.odom else { return 0.0 };
        let to = self.current.map_or(self.cell, |c| c.target_cell);
        self.ground.arc_near(self.cell, to, at[0], at[1])
    }

    fn report(&self, status: u32, now: Clock, out: &mut impl FnMut(RosOutput)) {
        let at = self
            .odom
            .map_or_else(|| self.ground.cell_pose(self.cell).to_array(), |(_, p)| p);
        out(RosOutput::Progress(Progress {
            stage_done: self.stage_done,
            robot: self.me,
            cell: self.cell,
            prev_cell: self.prev_cell,
            status,
            arc: self.arc(),
            x: at[0],
            y: at[1],
            theta: at[2],
            sent_ns: now.wall_ns,
        }));
    }
}

/// The route robot `me` follows from joint state `state` under `weights`,
/// if nothing changes: the poses of the cells it passes, in order, from its
/// cell at `state` to its goal.
pub fn planned_route(
    view: &TableView<'_>,
    state: u64,
    weights: &[f64],
    me: usize,
) -> Result<Vec<[f64; 3]>, TableLookupError> {
    let Some(entry) = select::select(view, state, weights)? else {
        return Ok(Vec::new());
    };
    let walk = select::walk(view, state, entry)?;
    let mut cells: Vec<u32> = walk.states.iter().map(|&s| view.cell_of(s, me)).collect();
    cells.dedup();
    Ok(cells.into_iter().map(|c| view.pose(me, c)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fleet::stage::tests::table_bytes;

    fn at(ms: u64) -> Clock {
        Clock {
            mono: Duration::from_millis(ms),
            wall_ns: 1_000_000_000 + ms * 1_000_000,
        }
    }

    fn odom(p: [f64; 3]) -> Odom {
        Odom {
            frame_id: "map".into(),
            x: p[0],
            y: p[1],
            theta: p[2],
        }
    }

    fn progress(out: &[RosOutput]) -> Vec<Progress> {
        out.iter()
            .filter_map(|o| match o {
                RosOutput::Progress(p) => Some(*p),
                _ => None,
            })
            .collect()
    }

    fn machine(view: &TableView<'_>) -> (AdapterMachine, Vec<RosOutput>) {
        let mut out = Vec::new();
        let m = AdapterMachine::new(
            view.meta(),
            view.roadmaps(),
            0,
            AdapterSettings::default(),
            at(0),
            &mut |o| out.push(o),
        )
        .unwrap();
        (m, out)
    }

    fn command(view: &TableView<'_>, stage: u64, kind: u32, from: u32, to: u32, sent_ms: u64) -> Command {
        let p = view.pose(0, to);
        Command {
            stage,
            robot: 0,
            kind,
            from_cell: from,
            target_cell: to,
            x: p[0],
            y: p[1],
            theta: p[2],
            sent_ns: 1_000_000_000 + sent_ms * 1_000_000,
            ..Command::default()
        }
    }

    #[test]
    fn holds_until_placed_and_refuses_a_robot_far_from_its_start() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).unwrap();
        let (mut m, out) = machine(&view);
        assert!(matches!(out.as_slice(), [RosOutput::Hold(true)]), "{out:?}");
        let start = view.pose(0, 0);
        let far = [start[0] + 1.0, start[1], start[2]];
        let err = m.odometry(&odom(far), at(10), &mut |_| {}).unwrap_err();
        let AdapterRefusal::FarFromStart { distance, cell, .. } = err.clone();
        assert!((distance - 1.0).abs() < 1e-9, "{err}");
        assert_eq!(cell, 0);
        assert!(err.to_string().contains("1.000 m from its start cell 0"), "{err}");
        // Close enough: stage 0 is reported, once.
        let mut out = Vec::new();
        m.odometry(&odom([start[0] + 0.1, start[1], 0.0]), at(20), &mut |o| {
            out.push(o)
        })
        .unwrap();
        m.odometry(&odom(start), at(30), &mut |o| out.push(o)).unwrap();
        let p = progress(&out);
        assert_eq!(p.len(), 1, "{out:?}");
        assert_eq!(
            (p[0].stage_done, p[0].cell, p[0].status),
            (0, 0, progress_status::DONE)
        );
        assert!(m.started());
    }

    #[test]
    fn a_move_sends_the_goal_then_lifts_hold_and_ends_within_tolerance() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).unwrap();
        let (mut m, _) = machine(&view);
        let start = view.pose(0, 0);
        m.odometry(&odom(start), at(10), &mut |_| {}).unwrap();
        let mut out = Vec::new();
        m.command(
            command(&view, 1, command_kind::MOVE, 0, 1, 20),
            at(20),
            &mut |o| out.push(o),
        );
        let target = view.pose(0, 1);
        let goal = out
            .iter()
            .position(|o| matches!(o, RosOutput::Goal(g) if *g == target));
        let lift = out.iter().position(|o| matches!(o, RosOutput::Hold(false)));
        assert!(
            goal.is_some() && lift.is_some() && goal < lift,
            "goal before the hold lifts: {out:?}"
        );
        assert!(out.iter().any(|o| matches!(o, RosOutput::Plan { .. })), "{out:?}");
        // Halfway: not done. Within tolerance: done, at cell 1.
        let mid = [(start[0] + target[0]) / 2.0, (start[1] + target[1]) / 2.0, 0.0];
        let mut out = Vec::new();
        m.odometry(&odom(mid), at(100), &mut |o| out.push(o)).unwrap();
        assert!(progress(&out).is_empty(), "{out:?}");
        m.odometry(&odom([target[0] + 0.03, target[1], 0.0]), at(200), &mut |o| {
            out.push(o)
        })
        .unwrap();
        let p = progress(&out);
        assert_eq!(p.len(), 1, "{out:?}");
        assert_eq!((p[0].stage_done, p[0].cell, p[0].prev_cell), (1, 1, 0));
        // The same command again is not a new stage.
        let mut out = Vec::new();
        m.command(
            command(&view, 1, command_kind::MOVE, 0, 1, 20),
            at(210),
            &mut |o| out.push(o),
        );
        assert!(out.is_empty(), "{out:?}");
    }

    #[test]
    fn halt_now_sets_hold_before_anything_else_and_the_stage_is_resent() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).unwrap();
        let (mut m, _) = machine(&view);
        m.odometry(&odom(view.pose(0, 0)), at(10), &mut |_| {}).unwrap();
        m.command(
            command(&view, 1, command_kind::MOVE, 0, 1, 20),
            at(20),
            &mut |_| {},
        );
        let mut out = Vec::new();
        m.command(
            command(&view, 1, command_kind::HALT_NOW, 0, 1, 30),
            at(30),
            &mut |o| out.push(o),
        );
        assert!(matches!(out[0], RosOutput::Hold(true)), "{out:?}");
        let p = progress(&out);
        assert_eq!((p[0].status, p[0].stage_done), (progress_status::HALTED, 0));
        assert!(m.hold());
        // Sent again: the goal again, the hold lifted.
        let mut out = Vec::new();
        m.command(
            command(&view, 1, command_kind::MOVE, 0, 1, 40),
            at(40),
            &mut |o| out.push(o),
        );
        assert!(out.iter().any(|o| matches!(o, RosOutput::Hold(false))), "{out:?}");
        assert!(!m.hold());
    }

    #[test]
    fn halted_for_stale_odometry_the_robot_holds_until_odometry_is_back() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).unwrap();
        let (mut m, _) = machine(&view);
        m.odometry(&odom(view.pose(0, 0)), at(10), &mut |_| {}).unwrap();
        m.command(
            command(&view, 1, command_kind::MOVE, 0, 1, 20),
            at(20),
            &mut |_| {},
        );
        // Odometry stopped at 10 ms; the executor halts the robot at 3 s.
        let mut out = Vec::new();
        m.tick(at(1500), &mut |o| out.push(o));
        m.command(
            command(&view, 1, command_kind::HALT_NOW, 0, 1, 3000),
            at(3000),
            &mut |o| out.push(o),
        );
        assert!(
            progress(&out).is_empty(),
            "HALTED reported without odometry: {out:?}"
        );
        assert!(m.hold());
        let mut out = Vec::new();
        m.odometry(&odom(view.pose(0, 0)), at(5000), &mut |o| out.push(o))
            .unwrap();
        let p = progress(&out);
        assert_eq!(
            (p.len(), p[0].status, p[0].stage_done),
            (1, progress_status::HALTED, 0),
            "{out:?}"
        );
        // With fresh odometry a HALT_NOW is reported at once (the test above).
    }

    #[test]
    fn a_halt_holds_and_ends_its_stage_at_once() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).unwrap();
        let (mut m, _) = machine(&view);
        m.odometry(&odom(view.pose(0, 0)), at(10), &mut |_| {}).unwrap();
        let mut out = Vec::new();
        m.command(
            command(&view, 1, command_kind::HALT, 0, 0, 20),
            at(20),
            &mut |o| out.push(o),
        );
        assert!(
            matches!(
                out.iter().find(|o| matches!(o, RosOutput::Hold(_))),
                Some(RosOutput::Hold(true))
            ),
            "{out:?}"
        );
        let p = progress(&out);
        assert_eq!((p[0].stage_done, p[0].cell, p[0].prev_cell), (1, 0, 0));
    }

    #[test]
    fn bad_odometry_is_noted_once_and_ignored_and_silence_is_noted() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).unwrap();
        let (mut m, _) = machine(&view);
        let start = view.pose(0, 0);
        let mut out = Vec::new();
        for _ in 0..3 {
            let mut o = odom(start);
            o.frame_id = "odom".into();
            m.odometry(&o, at(10), &mut |o| out.push(o)).unwrap();
            m.odometry(&odom([f64::NAN, start[1], 0.0]), at(10), &mut |o| out.push(o))
                .unwrap();
            m.odometry(&odom([start[0], f64::INFINITY, 0.0]), at(10), &mut |o| {
                out.push(o)
            })
            .unwrap();
        }
        let notes: Vec<_> = out.iter().filter(|o| matches!(o, RosOutput::Note(_))).collect();
        assert_eq!(
            notes.len(),
            2,
            "one frame note and one non-finite note until a good sample: {notes:?}"
        );
        assert!(!m.started(), "nothing usable arrived");
        let mut out = Vec::new();
        m.tick(at(1500), &mut |o| out.push(o));
        m.tick(at(1600), &mut |o| out.push(o));
        assert_eq!(out.len(), 1, "{out:?}");
        assert!(matches!(out[0], RosOutput::Note(RosNote::OdometryStopped { .. })));
        let mut out = Vec::new();
        m.odometry(&odom(start), at(1700), &mut |o| out.push(o)).unwrap();
        assert!(
            out.iter()
                .any(|o| matches!(o, RosOutput::Note(RosNote::OdometryBack))),
            "{out:?}"
        );
    }

    #[test]
    fn the_planned_route_is_the_selected_strategy_of_the_robot() {
        let bytes = table_bytes("scenarios/crossing.json");
        let view = TableView::parse(&bytes).unwrap();
        let w = view.meta().weights.clone();
        let route = planned_route(&view, view.start_state(), &w, 0).unwrap();
        let goal = view.goal_cell(0);
        assert_eq!(route.first(), Some(&view.pose(0, 0)));
        assert_eq!(route.last(), Some(&view.pose(0, goal)));
        assert_eq!(
            route.len() as u32,
            goal + 1,
            "a fixed path visits each of its cells once"
        );
    }
}
