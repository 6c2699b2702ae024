#!/usr/bin/env python3
"""Check the peers against each other (no paracord involved).

    selftest.py [--only NAME ...]

Run it inside a network namespace (selftest.sh makes one): it starts
robot.py, listen.py and publish.py processes and drives a robot from this
process over DDS. Prints one line per check and closes with
"N passed, M failed"; exit 0 only if none failed.
"""

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import ros2dds as r

from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
PY = sys.executable
RESULTS = []


def check(name: str, ok: bool, detail: str = ""):
    RESULTS.append(ok)
    print(f"{'ok  ' if ok else 'FAIL'} {name}" + (f": {detail}" if detail else ""), flush=True)
    return ok


class Proc:
    """A peer process whose stderr JSON events are collected by a thread."""

    def __init__(self, script, *args):
        self.p = subprocess.Popen([PY, os.path.join(HERE, script), *map(str, args)],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.events, self.lines = [], []
        self._t = threading.Thread(target=self._pump, daemon=True)
        self._t.start()

    def _pump(self):
        for line in self.p.stderr:
            self.lines.append(line.rstrip("\n"))
            try:
                self.events.append(json.loads(line))
            except ValueError:
                pass

    def wait_event(self, kind, timeout=10.0, **match):
        end = time.monotonic() + timeout
        while True:
            for e in list(self.events):
                if e.get("event") == kind and all(e.get(k) == v for k, v in match.items()):
                    return e
            if time.monotonic() >= end:
                return None
            time.sleep(0.01)

    def finish(self, timeout=15.0):
        """Read all of stdout and wait for the exit; stderr stays with the pump."""
        timer = threading.Timer(timeout, self.p.kill)
        timer.start()
        out = self.p.stdout.read()
        self.p.wait()
        timer.cancel()
        self._t.join(2)
        return out

    def stop(self, sig=signal.SIGTERM, timeout=5.0):
        if self.p.poll() is None:
            self.p.send_signal(sig)
        try:
            return self.p.wait(timeout)
        except subprocess.TimeoutExpired:
            self.p.kill()
            self.p.wait()
            return None


def pose_stamped(x, y, theta, frame="map", sec=1, nanosec=2):
    return r.PoseStamped_(
        header=r.header(sec, nanosec, frame),
        pose=r.Pose_(position=r.Point_(x=x, y=y, z=0.0),
                     orientation=r.Quaternion_(x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2))))


class Driver:
    """Drives one robot from this process, the way paracord would."""

    def __init__(self, dp, ns):
        self.goal = DataWriter(dp, Topic(dp, f"rt{ns}/paracord/goal", r.PoseStamped_), qos=r.qos(depth=1))
        self.hold = DataWriter(dp, Topic(dp, f"rt{ns}/paracord/hold", r.Bool_), qos=r.qos(depth=1))
        self.odom = DataReader(dp, Topic(dp, f"rt{ns}/odom", r.Odometry_), qos=r.qos(depth=10))
        self.log = []  # (monotonic time, Odometry_)
        self._stop = False
        self._t = threading.Thread(target=self._pump, daemon=True)
        self._t.start()

    def _pump(self):
        while not self._stop:
            for s in self.odom.take(N=64):
                if isinstance(s, r.Odometry_):
                    self.log.append((time.monotonic(), s))
            time.sleep(0.005)

    def close(self):
        self._stop = True
        self._t.join()

    def matched(self, timeout=10.0):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if (self.goal.get_publication_matched_status().current_count >= 1
                    and self.hold.get_publication_matched_status().current_count >= 1
                    and self.odom.get_subscription_matched_status().current_count >= 1):
                return time.monotonic() - t0
            time.sleep(0.01)
        return None

    def since(self, t):
        return [s for (tt, s) in self.log if tt >= t]

    def wait_odom(self, pred, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for _, s in list(self.log):
                if pred(s):
                    return s
            time.sleep(0.01)
        return None


def xy(s):
    return (s.pose.pose.position.x, s.pose.pose.position.y)


def near(a, b, tol=1e-9):
    return all(abs(p - q) <= tol for p, q in zip(a, b))


def test_motion(dp):
    speed, rate = 2.0, 20.0
    robot = Proc("robot.py", "--namespace", "/r1", "--x", 1, "--y", 1, "--theta", 0.5,
                 "--speed", speed, "--rate", rate)
    try:
        check("robot ready", robot.wait_event("ready") is not None, " | ".join(robot.lines[-3:]))
        d = Driver(dp, "/r1")
        took = d.matched()
        check("robot discovered (goal, hold, odom matched)", took is not None,
              f"{took:.2f} s" if took is not None else "no match in 10 s")
        if took is None:
            return
        first = d.wait_odom(lambda s: True, 2.0)
        check("odometry arrives", first is not None)
        if first is None:
            return
        check("odom header.frame_id map, child base_link",
              first.header.frame_id == "map" and first.child_frame_id == "base_link",
              f"{first.header.frame_id!r} {first.child_frame_id!r}")
        q = first.pose.pose.orientation
        check("initial pose (1,1), yaw 0.5 as z=sin, w=cos",
              near(xy(first), (1, 1)) and near((q.z, q.w), (math.sin(0.25), math.cos(0.25))),
              f"{xy(first)} {q}")
        now = time.time()
        check("odom stamp is the wall clock", abs(first.header.stamp.sec + first.header.stamp.nanosec * 1e-9 - now) < 2)

        # A goal alone does not move it: hold is assumed true.
        d.goal.write(pose_stamped(4.0, 5.0, math.pi / 2))
        check("robot logs first goal", robot.wait_event("first_goal", x=4.0, y=5.0) is not None)
        t = time.monotonic()
        time.sleep(0.5)
        moved = [xy(s) for s in d.since(t) if not near(xy(s), (1, 1))]
        check("held until hold=false", not moved and len(d.since(t)) >= 5, f"{len(d.since(t))} msgs, moved {moved[:2]}")

        # Rate: ~20 Hz.
        msgs = d.since(t)
        check("publishes at --rate", 7 <= len(msgs) <= 13, f"{len(msgs)} msgs in 0.5 s at {rate} Hz")

        t_release = time.monotonic()
        d.hold.write(r.Bool_(data=False))
        check("robot logs hold false", robot.wait_event("hold", hold=False, changed=True) is not None)
        dist = math.hypot(3, 4)
        arrived = d.wait_odom(lambda s: near(xy(s), (4, 5)), dist / speed + 2.0)
        elapsed = time.monotonic() - t_release
        check("reaches the goal", arrived is not None, f"after {elapsed:.2f} s (ideal {dist / speed:.2f})")
        if arrived is None:
            return
        check("arrival time ~ distance/speed", dist / speed - 0.3 < elapsed < dist / speed + 0.6, f"{elapsed:.2f} s")
        q = arrived.pose.pose.orientation
        check("orientation = goal's on arrival", near((q.x, q.y, q.z, q.w), (0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4))),
              f"{q}")
        path = [xy(s) for s in d.since(t_release)]
        # Straight line from (1,1) to (4,5): cross product ~ 0; steps ≤ speed/rate.
        off = max(abs((p[0] - 1) * 4 - (p[1] - 1) * 3) / 5 for p in path)
        steps = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(path, path[1:])]
        check("moves in a straight line", off < 1e-9, f"max off-line {off:.2e}")
        check("steps of speed/rate", max(steps) <= speed / rate + 1e-9
              and sum(1 for s in steps if abs(s - speed / rate) < 1e-9) >= 10,
              f"max {max(steps):.4f}, expected {speed / rate}")
        moving = [s for s in d.since(t_release) if 0 < math.hypot(*xy(s)) and not near(xy(s), (4, 5)) and not near(xy(s), (1, 1))]
        if moving:
            tw = moving[len(moving) // 2].twist.twist.linear
            check("twist is speed in base_link", abs(math.hypot(tw.x, tw.y) - speed) < 1e-6, f"{tw}")
        check("robot logs arrived", robot.wait_event("arrived") is not None)

        # New goal, then hold=true part way: stops at once.
        d.goal.write(pose_stamped(-6.0, 5.0, 0.0))
        time.sleep(1.0)
        d.hold.write(r.Bool_(data=True))
        ev = robot.wait_event("hold", hold=True, changed=True)
        check("robot logs hold true", ev is not None)
        time.sleep(0.5)
        t = time.monotonic()
        time.sleep(0.5)
        after = [xy(s) for s in d.since(t)]
        check("stops at once on hold=true",
              after and all(near(p, after[0]) for p in after) and ev and near(after[0], (ev["x"], ev["y"]), 1e-9)
              and -6 < after[0][0] < 4 - 1.5,
              f"stopped at {after[0] if after else None}, hold event at {ev and (ev['x'], ev['y'])}")
        # Released again, it goes on to the latest goal.
        d.hold.write(r.Bool_(data=False))
        done = d.wait_odom(lambda s: near(xy(s), (-6, 5)), 10.0 / speed + 2)
        check("resumes to the latest goal", done is not None)
        d.close()
    finally:
        rc = robot.stop()
        check("robot exits 0 on SIGTERM", rc == 0, f"rc={rc}")
        check("robot logs exit", robot.wait_event("exit", timeout=1, signal="SIGTERM") is not None)
        if rc != 0:
            print("\n".join(robot.lines[-10:]))


def test_sigint():
    robot = Proc("robot.py", "--namespace", "/rint", "--x", 0, "--y", 0, "--theta", 0, "--speed", 1, "--rate", 5)
    robot.wait_event("ready")
    t = time.monotonic()
    rc = robot.stop(signal.SIGINT)
    check("robot exits 0 on SIGINT, promptly", rc == 0 and time.monotonic() - t < 1.0,
          f"rc={rc} in {time.monotonic() - t:.2f} s")


def test_faults(dp):
    rate = 20
    robots = {
        "nan": Proc("robot.py", "--namespace", "/fnan", "--x", 2, "--y", 3, "--theta", 0, "--speed", 1,
                    "--rate", rate, "--fault", "nan"),
        "frame": Proc("robot.py", "--namespace", "/fframe", "--x", 2, "--y", 3, "--theta", 0, "--speed", 1,
                      "--rate", rate, "--fault", "frame", "--frame", "world"),
        "silent": Proc("robot.py", "--namespace", "/fsilent", "--x", 2, "--y", 3, "--theta", 0, "--speed", 1,
                       "--rate", rate, "--fault", "silent-after:1.5"),
    }
    readers = {k: DataReader(dp, Topic(dp, f"rt/f{k}/odom", r.Odometry_), qos=r.qos(depth=100))
               for k in robots}
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 10 and not all(
                rd.get_subscription_matched_status().current_count for rd in readers.values()):
            time.sleep(0.01)
        check("three robots discovered", all(rd.get_subscription_matched_status().current_count
                                             for rd in readers.values()))
        time.sleep(1.2)
        got = [s for s in readers["nan"].take(N=100) if isinstance(s, r.Odometry_)]
        xs = [s.pose.pose.position.x for s in got]
        nan_at = [i for i, x in enumerate(xs) if math.isnan(x)]
        gaps = {b - a for a, b in zip(nan_at, nan_at[1:])}
        check("fault nan: every 5th message has x NaN", len(xs) >= 10 and gaps == {5}
              and all(x == 2.0 for x in xs if not math.isnan(x)) and all(s.pose.pose.position.y == 3.0 for s in got),
              f"{len(xs)} msgs, NaN at {nan_at}")
        got = [s for s in readers["frame"].take(N=100) if isinstance(s, r.Odometry_)]
        check("fault frame: frame_id odom_wrong", got and all(s.header.frame_id == "odom_wrong" for s in got),
              f"{len(got)} msgs, {set(s.header.frame_id for s in got)}")
        robots["silent"].wait_event("silent", timeout=3)
        before = [s for s in readers["silent"].take(N=100) if isinstance(s, r.Odometry_)]
        time.sleep(0.8)
        late = [s for s in readers["silent"].take(N=100) if isinstance(s, r.Odometry_)]
        ev = robots["silent"].wait_event("silent", timeout=0)
        check("fault silent-after: odometry for S seconds, then none", ev is not None and not late
              and 1.4 < ev["t"] < 1.8 and ev["published"] >= 20 and len(before) >= 10,
              f"event {ev}, {len(before)} msgs before, {len(late)} after")
    finally:
        for p in robots.values():
            p.stop()


def test_listen_publish():
    hold = {"data": False}
    goal = {"header": {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "map"},
            "pose": {"position": {"x": 1.5, "y": -2.0, "z": 0.0},
                     "orientation": {"x": 0.0, "y": 0.0, "z": 0.5, "w": 0.8660254037844386}}}
    plan = {"header": {"stamp": {"sec": 3, "nanosec": 4}, "frame_id": "map"}, "poses": [goal, goal]}

    for typ, topic, val in (("Bool", "/l1/paracord/hold", hold), ("PoseStamped", "/l1/paracord/goal", goal),
                            ("Path", "/l1/paracord/plan", plan)):
        lis = Proc("listen.py", "--topic", topic, "--type", typ, "--count", 1, "--timeout", 10)
        lis.wait_event("ready")
        pub = Proc("publish.py", "--topic", topic, "--type", typ, "--value", json.dumps(val))
        out = lis.finish()
        prc = pub.p.wait(15)
        lines = out.splitlines()
        check(f"listen {typ}: one sample, same value", lis.p.returncode == 0 and prc == 0 and len(lines) == 1
              and json.loads(lines[0]) == val, f"rc={lis.p.returncode}/{prc} {out[:120]!r}")
        ev = lis.wait_event("publication", timeout=0)
        check(f"listen {typ}: reports writer QoS", ev is not None and ev["qos"] ==
              {"reliability": "reliable", "durability": "volatile", "history": "keep-last", "depth": 1}, f"{ev}")

    # Transient-local plan: a late listener still gets it ...
    pub = Proc("publish.py", "--topic", "/l2/paracord/plan", "--type", "Path", "--value", json.dumps(plan),
               "--durability", "transient-local", "--wait-subscribers", 0, "--linger", 8)
    pub.wait_event("acked")
    time.sleep(0.3)
    lis = Proc("listen.py", "--topic", "/l2/paracord/plan", "--type", "Path", "--durability", "transient-local",
               "--count", 1, "--timeout", 6)
    out = lis.finish()
    check("transient-local plan reaches a late listener", lis.p.returncode == 0 and json.loads(out) == plan,
          f"rc={lis.p.returncode} {out[:80]!r}")
    # ... and a volatile late listener does not (proves the durability matters).
    lis = Proc("listen.py", "--topic", "/l2/paracord/plan", "--type", "Path", "--count", 1, "--timeout", 1.5)
    out = lis.finish()
    check("volatile late listener gets nothing (exit 1)", lis.p.returncode == 1 and out == "",
          f"rc={lis.p.returncode}")
    pub.stop()

    # A volatile writer with a transient-local reader: refused, reported, exit 1.
    lis = Proc("listen.py", "--topic", "/l3/paracord/plan", "--type", "Path", "--durability", "transient-local",
               "--count", 1, "--timeout", 4)
    lis.wait_event("ready")
    pub = Proc("publish.py", "--topic", "/l3/paracord/plan", "--type", "Path", "--value", json.dumps(plan),
               "--wait-subscribers", 0, "--linger", 3)
    lis.finish()
    ev = lis.wait_event("incompatible_qos", timeout=0)
    check("volatile writer vs transient-local listener: incompatible_qos, exit 1",
          lis.p.returncode == 1 and ev is not None and ev["policy"] == "durability", f"rc={lis.p.returncode} {ev}")
    pub.stop()

    # Timeout with no writer at all.
    lis = Proc("listen.py", "--topic", "/nobody", "--type", "Bool", "--timeout", 0.5)
    t = time.monotonic()
    lis.finish()
    check("listen times out with exit 1", lis.p.returncode == 1 and time.monotonic() - t < 3)


POSE_GOLDEN = {"type": "geometry_msgs/msg/PoseStamped", "value": {
    "header": {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "map"},
    "pose": {"position": {"x": 1.5, "y": -2, "z": 0},
             "orientation": {"x": 0, "y": 0, "z": 0.5, "w": 0.8660254037844386}}}}
POSE_HEX = ("00010000" "01000000" "02000000" "04000000" "6d617000"  # header, sec, nanosec, "map"
            "000000000000f83f" "00000000000000c0" "0000000000000000"  # position 1.5, -2, 0
            "0000000000000000" "0000000000000000" "000000000000e03f"  # orientation x, y, z=0.5
            "aa4c58e87ab6eb3f")                                       # w=0.8660254037844386


def golden(items, *flags):
    p = subprocess.run([PY, os.path.join(HERE, "golden.py"), *flags], input=json.dumps(items),
                       capture_output=True, text=True, timeout=30)
    return p.returncode, p.stdout, p.stderr


def test_golden():
    rc, out, err = golden([POSE_GOLDEN, {"type": "std_msgs/msg/Bool", "value": {"data": True}}])
    check("golden PoseStamped and Bool bytes", rc == 0 and json.loads(out) == [POSE_HEX, "0001000001"],
          out.strip() or err.strip())
    # The same bytes from the other implementation (cyclonedds' own CDR).
    ps = r.from_value("PoseStamped", POSE_GOLDEN["value"])
    check("cyclonedds serialises PoseStamped to the same bytes", ps.serialize().hex() == POSE_HEX)
    rc, out, err = golden([{"type": "geometry_msgs/msg/PoseStamped", "hex": POSE_HEX},
                           {"type": "std_msgs/msg/Bool", "hex": "0001000001000000"}], "--decode")
    dec = json.loads(out) if rc == 0 else None
    check("golden --decode gives the values back (3 padding bytes accepted)",
          dec == [POSE_GOLDEN, {"type": "std_msgs/msg/Bool", "value": {"data": True}}], out.strip() or err.strip())
    rc, out, err = golden([POSE_GOLDEN, {"type": "std_msgs/msg/Bool", "value": {"data": 1}}])
    check("golden refuses a bad value: exit 2, names it", rc == 2 and out == "" and "input[1]" in err
          and "value.data" in err, err.strip())
    rc, out, err = golden([{"type": "std_msgs/msg/Bool", "hex": "00010000"}], "--decode")
    check("golden --decode refuses short bytes: exit 2", rc == 2 and "input[0]" in err, err.strip())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", nargs="*", default=None)
    args = ap.parse_args()
    print(f"CYCLONEDDS_URI={os.environ.get('CYCLONEDDS_URI')}", flush=True)
    dp = DomainParticipant(0)
    tests = {"golden": test_golden, "motion": lambda: test_motion(dp), "sigint": test_sigint,
             "faults": lambda: test_faults(dp), "listen": test_listen_publish}
    for name, fn in tests.items():
        if args.only is None or name in args.only:
            try:
                fn()
            except Exception as e:  # a crash is a failure, not a silent stop
                check(f"{name} ran", False, repr(e))
    failed = RESULTS.count(False)
    print(f"{len(RESULTS) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
