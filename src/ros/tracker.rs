//! `paracord ros-tracker`: one robot's tracker for a robot driven by its
//! own ROS 2 stack. On the fleet side it is a tracker like
//! [`crate::fleet::tracker`] (commands in; progress and pose telemetry out,
//! over shared memory); on the robot side it publishes hold, goal and plan
//! and reads odometry over DDS. The rules are [`crate::ros::adapter`].
//!
//! The process waits on events only: an iceoryx2 wait set holds the fleet's
//! wake-up listener and a private one that the DDS reader thread notifies
//! on each odometry sample, with a deadline for the steady republishing of
//! hold and goal.

use std::net::IpAddr;
use std::time::Duration;

use crate::ros::adapter::AdapterSettings;

/// Topic names, full ROS names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RosTopics {
    /// `geometry_msgs/msg/PoseStamped` out: the stage's target.
    pub goal: String,
    /// `std_msgs/msg/Bool` out: true while the robot must hold.
    pub hold: String,
    /// `nav_msgs/msg/Path` out: the remaining planned route.
    pub plan: String,
    /// In: `nav_msgs/msg/Odometry` (or `geometry_msgs/msg/PoseStamped` when
    /// `pose_stamped`).
    pub odom: String,
    /// The odometry topic carries `PoseStamped` instead of `Odometry`.
    pub pose_stamped: bool,
}

impl RosTopics {
    /// The defaults under `namespace`: `<ns>/paracord/goal`,
    /// `<ns>/paracord/hold`, `<ns>/paracord/plan`, `<ns>/odom`.
    pub fn under(namespace: &str) -> RosTopics {
        RosTopics {
            goal: super::topic_name(namespace, "paracord/goal"),
            hold: super::topic_name(namespace, "paracord/hold"),
            plan: super::topic_name(namespace, "paracord/plan"),
            odom: super::topic_name(namespace, "odom"),
            pose_stamped: false,
        }
    }
}

/// How `paracord ros-tracker` is started.
#[derive(Clone, Debug)]
pub struct RosTrackerOptions {
    /// Fleet name.
    pub fleet: String,
    /// Robot name.
    pub robot: String,
    /// Topics.
    pub topics: RosTopics,
    /// Frame, tolerances and odometry timeout.
    pub settings: AdapterSettings,
    /// Hold and goal republished this many times a second.
    pub republish_hz: f64,
    /// DDS domain.
    pub domain: u16,
    /// Local addresses DDS may use (none: all).
    pub networks: Vec<IpAddr>,
}

/// Runs the tracker until STOP, a termination signal, or a refusal.
#[cfg(feature = "ros2")]
pub fn run(opts: &RosTrackerOptions) -> Result<(), super::RosError> {
    imp::run(opts)
}

/// Without the `ros2` feature: says how to get it.
#[cfg(not(feature = "ros2"))]
pub fn run(_opts: &RosTrackerOptions) -> Result<(), super::RosError> {
    Err(super::RosError::NotBuilt {
        command: "ros-tracker",
    })
}

#[cfg(feature = "ros2")]
mod imp {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use std::time::{Duration, Instant};

    use crossbeam::channel;
    use iceoryx2::prelude::*;
    use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
    use ros2_client::dds::Publisher;

    use super::RosTrackerOptions;
    use crate::fleet::executor::SystemClock;
    use crate::fleet::ipc::{
        self, control_kind, Control, IpcError, PoseReport, Progress, Receiver, Sender, Wakeup,
    };
    use crate::model::cells::RoadmapGeometry;
    use crate::ros::adapter::{planned_route, AdapterMachine, Odom, RosOutput};
    use crate::ros::dds::{self, types, DdsOptions, RosNode, TopicQos};
    use crate::ros::msg::{self, Header, NavPath, Odometry, PoseStamped, Time};
    use crate::ros::RosError;

    fn say(robot: &str, msg: std::fmt::Arguments<'_>) {
        eprintln!("paracord ros-tracker {robot}: {msg}");
    }

    /// The private wake-up service the odometry thread notifies.
    fn odom_events(
        node: &Node<ipc::Svc>,
        fleet: &str,
        robot: &str,
    ) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Svc>, RosError> {
        let name = format!("paracord/{fleet}/ros/{robot}/odometry");
        let service_name = ServiceName::new(&name)
            .map_err(|e| RosError::Runtime(format!("service name {name:?}: {e:?}")))?;
        node.service_builder(&service_name)
            .event()
            .open_or_create()
            .map_err(|e| RosError::Runtime(format!("opening {name}: {e:?}")))
    }

    /// The DDS side's output: where hold, goal and plan go.
    struct RobotSide {
        hold: Publisher<msg::Bool>,
        goal: Publisher<PoseStamped>,
        plan: Publisher<NavPath>,
        topics: super::RosTopics,
        frame: String,
    }

    impl RobotSide {
        fn stamped(&self, p: [f64; 3]) -> PoseStamped {
            PoseStamped {
                header: Header {
                    stamp: Time::from_unix_ns(ipc::now_ns()),
                    frame_id: self.frame.clone(),
                },
                pose: msg::Pose::planar(p[0], p[1], p[2]),
            }
        }

        fn hold(&self, h: bool) -> Result<(), RosError> {
            dds::publish(&self.hold, &self.topics.hold, msg::Bool { data: h })
        }

        fn goal(&self, p: [f64; 3]) -> Result<(), RosError> {
            dds::publish(&self.goal, &self.topics.goal, self.stamped(p))
        }

        fn plan(&self, route: &[[f64; 3]]) -> Result<(), RosError> {
            let path = NavPath {
                header: Header {
                    stamp: Time::from_unix_ns(ipc::now_ns()),
                    frame_id: self.frame.clone(),
                },
                poses: route.iter().map(|p| self.stamped(*p)).collect(),
            };
            dds::publish(&self.plan, &self.topics.plan, path)
        }
    }

    pub(super) fn run(opts: &RosTrackerOptions) -> Result<(), RosError> {
        let robot = opts.robot.as_str();
        ipc::check_fleet_name(&opts.fleet)?;
        let node = ipc::node(&opts.fleet, &format!("track.{robot}"))?;
        let wake = Wakeup::new(&node, &opts.fleet)?;
        let tables = ipc::TableReceiver::for_robot(&node, &opts.fleet, robot)?;
        let control = Receiver::new(ipc::control_service(&node, &opts.fleet)?, "control")?;

        // The robot side first, so the robot holds from the start.
        let mut ros = RosNode::new(
            &format!(
                "paracord_tracker_{}",
                crate::ros::default_namespace(robot).trim_start_matches('/')
            ),
            &DdsOptions {
                domain: opts.domain,
                networks: opts.networks.clone(),
            },
        )?;
        let side = RobotSide {
            hold: ros.publisher(&opts.topics.hold, types::BOOL, TopicQos::Latest)?,
            goal: ros.publisher(&opts.topics.goal, types::POSE_STAMPED, TopicQos::Latest)?,
            plan: ros.publisher(&opts.topics.plan, types::PATH, TopicQos::Latched)?,
            topics: opts.topics.clone(),
            frame: opts.settings.frame.clone(),
        };
        side.hold(true)?;

        // The table: the robot's geometry, and the plan's routes.
        let mut told = Duration::from_secs(2);
        let mut stop = false;
        let mut heard: Vec<Control> = Vec::new();
        let table = tables.wait_for(&wake, |waited, _| {
            if waited >= told {
                say(
                    robot,
                    format_args!("waiting for the table of fleet {:?}", opts.fleet),
                );
                told = waited + Duration::from_secs(10);
            }
            control.drain(|c| {
                stop |= c.kind == control_kind::STOP;
                heard.push(c);
            })?;
            let _ = side.hold(true);
            Ok::<_, IpcError>(stop)
        })?;
        let Some(mut table) = table else {
            side.hold(true)?;
            return Ok(());
        };
        let meta = table.layout().meta().clone();
        let roadmaps: Option<Vec<RoadmapGeometry>> = table.layout().roadmaps().map(|r| r.to_vec());
        let me = crate::ros::robot_index(&meta, robot)?;
        if meta.collision_model != crate::model::scenario::CollisionModel::DelayRobust {
            say(
                robot,
                format_args!(
                    "warning: this table's collision model is {:?}: it is collision-free only if every robot keeps the planned timing, which a robot's own stack does not promise; build with \"collision_model\": \"delay_robust\"",
                    meta.collision_model
                ),
            );
        }

        let commands = Receiver::new(ipc::command_service(&node, &opts.fleet, robot)?, "command")?;
        let progress = Sender::new(ipc::progress_service(&node, &opts.fleet, robot)?, "progress")?;
        let poses = Sender::new(ipc::pose_service(&node, &opts.fleet, robot)?, "pose")?;
        wake.notify(ipc::EV_HELLO)?;

        // Odometry: a thread blocks on the DDS reader and wakes us through
        // a private event.
        let odom_service = odom_events(&node, &opts.fleet, robot)?;
        let odom_listener = odom_service
            .listener_builder()
            .create()
            .map_err(|e| RosError::Runtime(format!("creating the odometry listener: {e:?}")))?;
        let (tx, rx) = channel::bounded::<Result<Odom, RosError>>(256);
        let quit = Arc::new(AtomicBool::new(false));
        let reader = {
            let quit = quit.clone();
            let fleet = opts.fleet.clone();
            let robot = robot.to_string();
            let topic = opts.topics.odom.clone();
            let pose_stamped = opts.topics.pose_stamped;
            let sub_odom = (!pose_stamped)
                .then(|| ros.subscription::<Odometry>(&topic, types::ODOMETRY, TopicQos::Sensor))
                .transpose()?;
            let sub_pose = pose_stamped
                .then(|| ros.subscription::<PoseStamped>(&topic, types::POSE_STAMPED, TopicQos::Sensor))
                .transpose()?;
            std::thread::Builder::new()
                .name("odometry".into())
                .spawn(move || {
                    let r = read_odometry(&fleet, &robot, &topic, sub_odom, sub_pose, &tx, &quit);
                    if let Err(e) = r {
                        let _ = tx.send(Err(e));
                    }
                })
                .map_err(|e| RosError::Runtime(format!("starting the odometry thread: {e}")))?
        };

        let clock = SystemClock::start();
        let mut out: Vec<RosOutput> = Vec::new();
        let mut machine = AdapterMachine::new(
            &meta,
            roadmaps.as_deref(),
            me,
            opts.settings.clone(),
            clock.now(),
            &mut |o| out.push(o),
        )
        .map_err(|source| RosError::Ground {
            robot: robot.into(),
            source,
        })?;
        say(
            robot,
            format_args!(
                "waiting for odometry on {} (frame {:?}); goal {}, hold {}, plan {}",
                opts.topics.odom, opts.settings.frame, opts.topics.goal, opts.topics.hold, opts.topics.plan
            ),
        );
        let waitset = WaitSetBuilder::new()
            .create::<ipc::Svc>()
            .map_err(|e| RosError::Runtime(format!("creating the wait set: {e:?}")))?;
        let _fleet_guard = waitset
            .attach_notification(&wake.listener)
            .map_err(|e| RosError::Runtime(format!("attaching the fleet listener: {e:?}")))?;
        let _odom_guard = waitset
            .attach_notification(&odom_listener)
            .map_err(|e| RosError::Runtime(format!("attaching the odometry listener: {e:?}")))?;

        // Weights heard, by sequence number, for the plan.
        let mut weights: Vec<Control> = heard
            .into_iter()
            .filter(|c| c.kind == control_kind::WEIGHTS)
            .collect();
        let period = Duration::from_secs_f64(1.0 / opts.republish_hz);
        let mut republish = Instant::now() + period;
        let mut ctx = Ctx {
            robot,
            side: &side,
            progress: &progress,
            poses: &poses,
            wake: &wake,
        };
        let result = (|| -> Result<(), RosError> {
            loop {
                ctx.carry_out(&mut out, |state, version, seq| {
                    plan_for(&tables, &mut table, &meta, &weights, me, state, version, seq)
                })?;
                let now = Instant::now();
                if now >= republish {
                    side.hold(machine.hold())?;
                    if let Some(g) = machine.goal() {
                        side.goal(g)?;
                    }
                    republish = now + period;
                }
                let timeout = republish
                    .saturating_duration_since(Instant::now())
                    .min(machine.wait(clock.now()));
                let mut signal = false;
                let mut hello = false;
                let r = waitset
                    .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout)
                    .map_err(|e| RosError::Runtime(format!("waiting: {e:?}")))?;
                if matches!(
                    r,
                    iceoryx2::waitset::WaitSetRunResult::TerminationRequest
                        | iceoryx2::waitset::WaitSetRunResult::Interrupt
                ) {
                    signal = true;
                }
                wake.listener
                    .try_wait(|a| hello |= a.id == ipc::EV_HELLO)
                    .map_err(|e| RosError::Runtime(format!("reading fleet events: {e:?}")))?;
                odom_listener
                    .try_wait(|_| {})
                    .map_err(|e| RosError::Runtime(format!("reading odometry events: {e:?}")))?;
                if signal {
                    say(
                        robot,
                        format_args!("signal received; robot told to hold, exiting"),
                    );
                    machine.stop(&mut |o| out.push(o));
                    ctx.carry_out(&mut out, |_, _, _| Ok(Vec::new()))?;
                    return Ok(());
                }
                if hello {
                    progress.update_connections()?;
                }
                let mut stop = false;
                control.drain(|c| {
                    stop |= c.kind == control_kind::STOP;
                    if c.kind == control_kind::WEIGHTS && !weights.iter().any(|w| w.seq == c.seq) {
                        weights.push(c);
                    }
                })?;
                if stop {
                    say(robot, format_args!("STOP: robot told to hold, exiting"));
                    machine.stop(&mut |o| out.push(o));
                    ctx.carry_out(&mut out, |_, _, _| Ok(Vec::new()))?;
                    return Ok(());
                }
                let now = clock.now();
                // HALT_NOW first: hold before anything else.
                let mut heard: Vec<ipc::Command> = Vec::new();
                commands.drain(|c| heard.push(c))?;
                heard.sort_by_key(|c| c.kind != ipc::command_kind::HALT_NOW);
                for c in heard {
                    machine.command(c, now, &mut |o| out.push(o));
                    ctx.carry_out(&mut out, |state, version, seq| {
                        plan_for(&tables, &mut table, &meta, &weights, me, state, version, seq)
                    })?;
                }
                while let Ok(o) = rx.try_recv() {
                    let o = o?;
                    machine
                        .odometry(&o, clock.now(), &mut |x| out.push(x))
                        .map_err(|source| RosError::Refused {
                            robot: robot.into(),
                            source,
                        })?;
                }
                machine.tick(clock.now(), &mut |o| out.push(o));
            }
        })();
        if result.is_err() {
            // Whatever went wrong, the robot is told to hold.
            let _ = side.hold(true);
            say(robot, format_args!("stopping on an error; robot told to hold"));
        }
        quit.store(true, Ordering::Relaxed);
        let _ = reader.join();
        // Keep the last hold available a moment for a reader that is slow.
        std::thread::sleep(Duration::from_millis(100));
        result
    }

    /// Carries out what the machine returns.
    struct Ctx<'a> {
        robot: &'a str,
        side: &'a RobotSide,
        progress: &'a Sender<Progress>,
        poses: &'a Sender<PoseReport>,
        wake: &'a Wakeup,
    }

    impl Ctx<'_> {
        fn carry_out(
            &mut self,
            out: &mut Vec<RosOutput>,
            mut route: impl FnMut(u64, u64, u64) -> Result<Vec<[f64; 3]>, NoPlan>,
        ) -> Result<(), RosError> {
            for o in out.drain(..) {
                match o {
                    RosOutput::Hold(h) => self.side.hold(h)?,
                    RosOutput::Goal(g) => self.side.goal(g)?,
                    RosOutput::Plan {
                        state,
                        table_version,
                        weights_seq,
                    } => match route(state, table_version, weights_seq) {
                        Ok(r) => self.side.plan(&r)?,
                        Err(why) => say(self.robot, format_args!("plan not published: {why}")),
                    },
                    RosOutput::Progress(p) => {
                        self.progress.send(p)?;
                        self.wake.notify(ipc::EV_PROGRESS)?;
                    }
                    RosOutput::Pose(p) => self.poses.send(p)?,
                    RosOutput::Note(n) => say(self.robot, format_args!("{n}")),
                }
            }
            Ok(())
        }
    }

    /// Why a plan could not be published (the fleet runs on regardless).
    #[derive(Debug, thiserror::Error)]
    enum NoPlan {
        #[error("table version {version} was refused here: {source}")]
        Refused {
            version: u64,
            source: crate::table::TableLoadError,
        },
        #[error("table version {0} has not arrived here")]
        NotArrived(u64),
        #[error("weights #{0} were not heard here")]
        UnknownWeights(u64),
        #[error(transparent)]
        Load(#[from] crate::table::TableLoadError),
        #[error(transparent)]
        Lookup(#[from] crate::table::TableLookupError),
        #[error(transparent)]
        Ipc(#[from] IpcError),
    }

    /// The route from `state` under the weights numbered `seq` (0: the
    /// table's), from table version `version`.
    #[allow(clippy::too_many_arguments)]
    fn plan_for(
        tables: &ipc::TableReceiver,
        table: &mut ipc::AttachedTable,
        meta: &crate::table::TableMeta,
        weights: &[Control],
        me: usize,
        state: u64,
        version: u64,
        seq: u64,
    ) -> Result<Vec<[f64; 3]>, NoPlan> {
        while table.version() != version {
            match tables.poll()? {
                Some(Ok(t)) => *table = t,
                Some(Err(refused)) => {
                    return Err(NoPlan::Refused {
                        version: refused.version,
                        source: refused.source,
                    })
                }
                None => return Err(NoPlan::NotArrived(version)),
            }
        }
        let w: Vec<f64> = if seq == 0 {
            meta.weights.clone()
        } else {
            let c = weights
                .iter()
                .find(|c| c.seq == seq)
                .ok_or(NoPlan::UnknownWeights(seq))?;
            c.weights[..(c.count as usize).min(c.weights.len())].to_vec()
        };
        let view = table.view()?;
        Ok(planned_route(&view, state, &w, me)?)
    }

    /// The odometry thread: takes every sample the DDS reader has, hands it
    /// over, and wakes the tracker.
    fn read_odometry(
        fleet: &str,
        robot: &str,
        topic: &str,
        mut odom: Option<ros2_client::dds::Subscription<Odometry>>,
        mut pose: Option<ros2_client::dds::Subscription<PoseStamped>>,
        tx: &channel::Sender<Result<Odom, RosError>>,
        quit: &AtomicBool,
    ) -> Result<(), RosError> {
        let node = ipc::node(fleet, &format!("track.{robot}.odometry"))?;
        let service = odom_events(&node, fleet, robot)?;
        let notifier = service
            .notifier_builder()
            .create()
            .map_err(|e| RosError::Runtime(format!("creating the odometry notifier: {e:?}")))?;
        let rt = |e: std::io::Error| RosError::Runtime(format!("waiting for odometry: {e}"));
        let mut poll = Poll::new().map_err(rt)?;
        if let Some(s) = odom.as_mut() {
            poll.registry()
                .register(s, Token(0), Interest::READABLE)
                .map_err(rt)?;
        }
        if let Some(s) = pose.as_mut() {
            poll.registry()
                .register(s, Token(0), Interest::READABLE)
                .map_err(rt)?;
        }
        fn dds_err<E: std::fmt::Debug>(topic: &str) -> impl Fn(E) -> RosError + '_ {
            move |e| RosError::Dds {
                what: format!("reading {topic}"),
                problem: format!("{e:?}"),
            }
        }
        let mut events = Events::with_capacity(16);
        while !quit.load(Ordering::Relaxed) {
            match poll.poll(&mut events, Some(Duration::from_millis(200))) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(rt(e)),
            }
            let mut any = false;
            if let Some(s) = &odom {
                while let Some((m, _)) = s.take().map_err(dds_err(topic))? {
                    any = true;
                    let _ = tx.try_send(Ok(Odom::at(&m.pose.pose, m.header.frame_id)));
                }
            }
            if let Some(s) = &pose {
                while let Some((m, _)) = s.take().map_err(dds_err(topic))? {
                    any = true;
                    let _ = tx.try_send(Ok(Odom::at(&m.pose, m.header.frame_id)));
                }
            }
            if any {
                notifier
                    .notify()
                    .map_err(|e| RosError::Runtime(format!("waking the tracker: {e:?}")))?;
            }
        }
        Ok(())
    }
}

/// The default republishing rate of hold and goal.
pub const REPUBLISH_HZ: f64 = 10.0;

/// The default odometry timeout.
pub const ODOM_TIMEOUT: Duration = Duration::from_secs(1);
