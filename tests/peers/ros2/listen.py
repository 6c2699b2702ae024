#!/usr/bin/env python3
"""Print what a ROS 2 topic carries, as an independent DDS subscriber.

    listen.py --topic /r1/paracord/goal --type PoseStamped [--count 1]
              [--timeout 10] [--durability volatile|transient-local]
              [--reliability reliable|best-effort] [--depth 10] [--domain 0]

--topic is a ROS name ("/r1/paracord/plan", mapped to the DDS topic
"rt/r1/paracord/plan") or a DDS name already starting with "rt/". --type is
PoseStamped, Bool, Path or Odometry (or the ROS name, e.g. nav_msgs/msg/Path).

stdout: one JSON line per received sample, in golden.py's value shape (ROS
field names, nested; non-finite floats as "NaN"/"Infinity"/"-Infinity"),
flushed at once. stderr: JSON event lines:
  {"event":"ready","topic":...,"qos":{...}}        the reader exists
  {"event":"publication","qos":{...},"type_name":...} a writer matched: its
                                                   offered QoS as discovered
  {"event":"incompatible_qos","policy":"durability","policy_id":2,"total":N}
                                                   a writer was refused
  {"event":"timeout","received":N}

Exit 0 after --count samples; 1 if --timeout passes first; 2 on bad usage.

QoS: the reader requests what the options say (default reliable, keep-last
10, volatile). A transient-local reader matches only a transient-local
writer, and is sent the writer's history when it joins late: so a listener
started after the Rust side published the plan receives it only if the plan
writer really is transient-local. The "publication" event shows the writer's
offered reliability, durability and history whatever the reader asked.
"""

import argparse
import math
import signal
import sys
import time

from peer_common import dds_topic_name, dumps
import ros2dds as r  # sets CYCLONEDDS_URI before any DDS entity exists

from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


# DDS QosPolicyId_t values (DDS 1.4, 2.2.2.1.4) of the policies a ROS reader
# and writer can disagree on.
POLICY_NAMES = {2: "durability", 3: "presentation", 4: "deadline", 5: "latency_budget",
                6: "ownership", 8: "liveliness", 10: "partition", 11: "reliability",
                12: "destination_order", 13: "history", 14: "resource_limits"}


def event(kind: str, **fields):
    line = {"event": kind}
    line.update(fields)
    print(dumps(line), file=sys.stderr, flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="print a ROS 2 topic's samples as JSON lines")
    ap.add_argument("--topic", required=True)
    ap.add_argument("--type", required=True, help="PoseStamped | Bool | Path | Odometry")
    ap.add_argument("--count", type=int, default=1, help="exit 0 after this many samples")
    ap.add_argument("--timeout", type=float, default=10.0, help="exit 1 after this many seconds")
    ap.add_argument("--durability", choices=("volatile", "transient-local"), default="volatile")
    ap.add_argument("--reliability", choices=("reliable", "best-effort"), default="reliable")
    ap.add_argument("--depth", type=int, default=10, help="keep-last depth of the reader")
    ap.add_argument("--domain", type=int, default=0)
    args = ap.parse_args(argv)
    try:
        dtype = r.lookup_type(args.type)
    except KeyError:
        ap.error(f"unknown --type {args.type!r}: PoseStamped, Bool, Path or Odometry")
    if args.count < 1 or args.depth < 1 or not (args.timeout > 0 and math.isfinite(args.timeout)):
        ap.error("--count and --depth must be at least 1, --timeout positive")

    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))

    topic_name = dds_topic_name(args.topic)
    dp = DomainParticipant(args.domain)
    q = r.qos(reliable=args.reliability == "reliable", depth=args.depth,
              transient_local=args.durability == "transient-local")
    reader = DataReader(dp, Topic(dp, topic_name, dtype), qos=q)
    ws = WaitSet(dp)
    ws.attach(ReadCondition(reader, SampleState.NotRead | ViewState.Any | InstanceState.Any))
    event("ready", topic=topic_name, type_name=dtype.__idl_typename__, qos=r.describe_qos(q))

    deadline = time.monotonic() + args.timeout
    received = 0
    seen_pubs = set()
    incompatible = 0

    def report_publications():
        for h in reader.get_matched_publications():
            if h not in seen_pubs:
                seen_pubs.add(h)
                ep = reader.get_matched_publication_data(h)
                if ep is not None:
                    event("publication", key=str(ep.key), type_name=ep.type_name,
                          qos=r.describe_qos(ep.qos))

    while not stop:
        report_publications()
        st = reader.get_requested_incompatible_qos_status()
        if st.total_count != incompatible:
            incompatible = st.total_count
            event("incompatible_qos", policy_id=st.last_policy_id,
                  policy=POLICY_NAMES.get(st.last_policy_id, f"policy_{st.last_policy_id}"),
                  total=st.total_count)
        samples = [s for s in reader.take(N=64) if isinstance(s, dtype)]  # not: writer gone etc.
        if samples:
            # A sample implies its writer has matched: report it first.
            report_publications()
        for s in samples:
            sys.stdout.write(dumps(r.to_value(s)) + "\n")
            sys.stdout.flush()
            received += 1
            if received >= args.count:
                return 0
        left = deadline - time.monotonic()
        if left <= 0:
            event("timeout", received=received)
            return 1
        ws.wait(duration(seconds=min(left, 0.05)))
    event("interrupted", received=received)
    return 1


if __name__ == "__main__":
    sys.exit(main())
