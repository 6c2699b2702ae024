#!/usr/bin/env python3
"""A simulated ROS 2 robot on plain DDS (the cyclonedds Python package).

    robot.py --namespace /r1 --x X --y Y --theta T --speed V --rate HZ
             [--frame map] [--domain 0]
             [--fault none|nan|frame|silent-after:SECONDS|silent-between:A:B]

It speaks to paracord the way a ROS 2 node on rmw_cyclonedds would:

  subscribes rt/<ns>/paracord/goal  geometry_msgs::msg::dds_::PoseStamped_
             rt/<ns>/paracord/hold  std_msgs::msg::dds_::Bool_
             (reliable, keep-last 1, volatile)
  publishes  rt/<ns>/odom           nav_msgs::msg::dds_::Odometry_
             (reliable, keep-last 10, volatile) at --rate Hz,
             header.frame_id = --frame, child_frame_id = "base_link"

Motion: it starts at (X, Y) facing T, held: hold is taken as true until a
`false` arrives. While hold is false and a goal has arrived, each publish
period it moves --speed / --rate metres in a straight line toward the newest
goal's position; on arrival it takes the goal's orientation quaternion. A
`true` hold stops it at once: no step is taken after it is read. The
orientation for a yaw theta is (0, 0, sin(theta/2), cos(theta/2)); twist is
the velocity of the last step in base_link (linear) and zero angular.

Faults: nan      every 5th odometry message has pose.position.x = NaN
        frame    header.frame_id is "odom_wrong"
        silent-between:A:B  no odometry from A to B seconds after start
                 (a gap; the robot keeps running and obeying commands)
        silent-after:S  no odometry after S seconds (the robot keeps
                 running and obeying commands, it only stops publishing)

Events go to stderr, one JSON object per line, e.g.
  {"event":"ready","robot":"/r1",...}
  {"event":"matched","robot":"/r1","topic":"rt/r1/paracord/goal","count":1}
  {"event":"first_goal","robot":"/r1","x":1.0,"y":2.0,"theta":0.0,...}
  {"event":"goal",...}   (each later goal)
  {"event":"hold","robot":"/r1","hold":false,"changed":true}
  {"event":"arrived","robot":"/r1","x":...,"y":...}
  {"event":"silent","robot":"/r1"}
  {"event":"exit","robot":"/r1","signal":"SIGTERM","published":N}
Nothing is written to stdout. SIGTERM or SIGINT: it leaves the loop within
50 ms, deletes its DDS entities and exits 0.

Discovery is loopback only: see cyclonedds-loopback.xml (imported through
ros2dds, which sets CYCLONEDDS_URI unless it is already set).
"""

import argparse
import math
import os
import signal
import sys
import time

from peer_common import dds_topic_name, dumps, ros_join
import ros2dds as r  # sets CYCLONEDDS_URI before any DDS entity exists

from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

POSE_COV = [0.0] * 36
TWIST_COV = [0.0] * 36
for i in (0, 7, 35):  # x, y, yaw
    POSE_COV[i] = 1e-3
    TWIST_COV[i] = 1e-3


def parse_fault(text: str):
    if text in ("none", "nan", "frame"):
        return text, None
    if text.startswith("silent-between:"):
        try:
            a, b = (float(v) for v in text.split(":")[1:3])
        except ValueError:
            a, b = -1.0, -1.0
        if 0 <= a < b and math.isfinite(b):
            return "gap", (a, b)
    if text.startswith("silent-after:"):
        try:
            secs = float(text.split(":", 1)[1])
        except ValueError:
            secs = -1.0
        if secs >= 0 and math.isfinite(secs):
            return "silent", secs
    raise argparse.ArgumentTypeError(
        f"bad --fault {text!r}: none, nan, frame, silent-after:SECONDS or silent-between:A:B")


def positive(text: str) -> float:
    v = float(text)
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number")
    return v


def non_negative(text: str) -> float:
    v = float(text)
    if not (v >= 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"{text!r} is not a non-negative number")
    return v


def finite(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def yaw_of(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class Robot:
    def __init__(self, args):
        self.args = args
        self.name = ros_join(args.namespace)
        self.fault, param = args.fault
        self.silent_after = param if self.fault == "silent" else None
        self.gap = param if self.fault == "gap" else None
        self.pos = [args.x, args.y, 0.0]
        self.orient = r.Quaternion_(x=0.0, y=0.0, z=math.sin(args.theta / 2), w=math.cos(args.theta / 2))
        self.vel_body = (0.0, 0.0)
        self.hold = True
        self.goal = None  # PoseStamped_
        self.arrived = False
        self.published = 0
        self.silenced = False
        self.stop_signal = None
        self.t0 = time.monotonic()

    def event(self, kind: str, **fields):
        line = {"event": kind, "robot": self.name, "t": round(time.monotonic() - self.t0, 3)}
        line.update(fields)
        print(dumps(line), file=sys.stderr, flush=True)

    # --- commands ---------------------------------------------------------

    def on_goal(self, g):
        p = g.pose.position
        if not all(math.isfinite(c) for c in (p.x, p.y, p.z)):
            self.event("bad_goal", reason="non-finite position", x=p.x, y=p.y, z=p.z)
            return
        first = self.goal is None
        self.goal = g
        self.arrived = False
        self.event("first_goal" if first else "goal", x=p.x, y=p.y, z=p.z,
                   theta=yaw_of(g.pose.orientation), frame_id=g.header.frame_id,
                   stamp={"sec": g.header.stamp.sec, "nanosec": g.header.stamp.nanosec})

    def on_hold(self, h):
        changed = h.data != self.hold
        self.hold = h.data
        if self.hold:
            self.vel_body = (0.0, 0.0)
        self.event("hold", hold=self.hold, changed=changed,
                   x=self.pos[0], y=self.pos[1])

    # --- motion -----------------------------------------------------------

    def step(self, dt: float):
        self.vel_body = (0.0, 0.0)
        if self.hold or self.goal is None or self.arrived:
            return
        gp = self.goal.pose.position
        delta = [gp.x - self.pos[0], gp.y - self.pos[1], gp.z - self.pos[2]]
        dist = math.sqrt(sum(d * d for d in delta))
        reach = self.args.speed * dt
        old = list(self.pos)
        if dist <= reach:
            self.pos = [gp.x, gp.y, gp.z]
            go = self.goal.pose.orientation
            self.orient = r.Quaternion_(x=go.x, y=go.y, z=go.z, w=go.w)
            self.arrived = True
        else:
            self.pos = [c + d / dist * reach for c, d in zip(self.pos, delta)]
        vx, vy = (self.pos[0] - old[0]) / dt, (self.pos[1] - old[1]) / dt
        yaw = yaw_of(self.orient)
        c, s = math.cos(yaw), math.sin(yaw)
        self.vel_body = (c * vx + s * vy, -s * vx + c * vy)
        if self.arrived:
            self.event("arrived", x=self.pos[0], y=self.pos[1], z=self.pos[2], theta=yaw)

    def odometry(self) -> r.Odometry_:
        n = self.published + 1
        x = math.nan if self.fault == "nan" and n % 5 == 0 else self.pos[0]
        frame = "odom_wrong" if self.fault == "frame" else self.args.frame
        return r.Odometry_(
            header=r.now_header(frame, time.time_ns()),
            child_frame_id="base_link",
            pose=r.PoseWithCovariance_(
                pose=r.Pose_(position=r.Point_(x=x, y=self.pos[1], z=self.pos[2]),
                             orientation=r.Quaternion_(x=self.orient.x, y=self.orient.y,
                                                       z=self.orient.z, w=self.orient.w)),
                covariance=list(POSE_COV)),
            twist=r.TwistWithCovariance_(
                twist=r.Twist_(linear=r.Vector3_(x=self.vel_body[0], y=self.vel_body[1], z=0.0),
                               angular=r.Vector3_()),
                covariance=list(TWIST_COV)),
        )

    # --- DDS loop ---------------------------------------------------------

    def run(self) -> int:
        a = self.args
        dp = DomainParticipant(a.domain)
        names = {
            "goal": dds_topic_name(ros_join(a.namespace, "paracord/goal")),
            "hold": dds_topic_name(ros_join(a.namespace, "paracord/hold")),
            "odom": dds_topic_name(ros_join(a.namespace, "odom")),
        }
        goal_reader = DataReader(dp, Topic(dp, names["goal"], r.PoseStamped_), qos=r.qos(depth=1))
        hold_reader = DataReader(dp, Topic(dp, names["hold"], r.Bool_), qos=r.qos(depth=1))
        odom_writer = DataWriter(dp, Topic(dp, names["odom"], r.Odometry_), qos=r.qos(depth=10))

        mask = SampleState.NotRead | ViewState.Any | InstanceState.Any
        ws = WaitSet(dp)
        ws.attach(ReadCondition(goal_reader, mask))
        ws.attach(ReadCondition(hold_reader, mask))

        def on_signal(signum, _frame):
            self.stop_signal = signal.Signals(signum).name

        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)

        self.event("ready", namespace=a.namespace, topics=names, x=self.pos[0], y=self.pos[1],
                   theta=a.theta, speed=a.speed, rate=a.rate, frame=a.frame, domain=a.domain,
                   fault=a.fault_text, pid=os.getpid())

        matched = {"goal": 0, "hold": 0, "odom": 0}
        period = 1.0 / a.rate
        next_tick = time.monotonic() + period
        while self.stop_signal is None:
            now = time.monotonic()
            wait = min(max(next_tick - now, 0.0), 0.05)
            if wait > 0:
                ws.wait(duration(seconds=wait))
            # Commands in the order they arrived on each topic; a hold read
            # here takes effect before the next step.
            for s in goal_reader.take(N=64):
                if isinstance(s, r.PoseStamped_):
                    self.on_goal(s)
            for s in hold_reader.take(N=64):
                if isinstance(s, r.Bool_):
                    self.on_hold(s)
            for key, ent in (("goal", goal_reader), ("hold", hold_reader), ("odom", odom_writer)):
                st = (ent.get_publication_matched_status() if key == "odom"
                      else ent.get_subscription_matched_status())
                if st.current_count != matched[key]:
                    matched[key] = st.current_count
                    self.event("matched", topic=names[key], count=st.current_count)
            if time.monotonic() < next_tick:
                continue
            next_tick += period
            if next_tick < time.monotonic():  # fell behind (paused): don't burst
                next_tick = time.monotonic() + period
            self.step(period)
            if self.silent_after is not None and time.monotonic() - self.t0 >= self.silent_after:
                if not self.silenced:
                    self.silenced = True
                    self.event("silent", published=self.published)
                continue
            if self.gap is not None:
                since = time.monotonic() - self.t0
                in_gap = self.gap[0] <= since < self.gap[1]
                if in_gap != self.silenced:
                    self.silenced = in_gap
                    self.event("silent" if in_gap else "odometry_back", published=self.published)
                if in_gap:
                    continue
            odom_writer.write(self.odometry())
            self.published += 1

        self.event("exit", signal=self.stop_signal, published=self.published,
                   x=self.pos[0], y=self.pos[1])
        del ws, goal_reader, hold_reader, odom_writer, dp
        return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="simulated ROS 2 robot on plain DDS")
    ap.add_argument("--namespace", required=True, help="ROS namespace, e.g. /r1")
    ap.add_argument("--x", type=finite, required=True)
    ap.add_argument("--y", type=finite, required=True)
    ap.add_argument("--theta", type=finite, required=True, help="initial yaw, radians")
    ap.add_argument("--speed", type=non_negative, required=True, help="m/s")
    ap.add_argument("--rate", type=positive, required=True, help="odometry rate, Hz")
    ap.add_argument("--frame", default="map", help="odometry header.frame_id")
    ap.add_argument("--domain", type=int, default=0)
    ap.add_argument("--fault", dest="fault_text", default="none",
                    help="none | nan | frame | silent-after:SECONDS | silent-between:A:B")
    args = ap.parse_args(argv)
    try:
        args.fault = parse_fault(args.fault_text)
    except argparse.ArgumentTypeError as e:
        ap.error(str(e))
    if not 0 <= args.domain <= 232:
        ap.error("--domain must be 0..232")
    return Robot(args).run()


if __name__ == "__main__":
    sys.exit(main())
