#!/usr/bin/env python3
"""Publish ROS 2 samples on a topic, as an independent DDS writer.

    publish.py --topic /r1/paracord/hold --type Bool --value '{"data": false}'
               [--value ...] [--durability volatile|transient-local]
               [--reliability reliable|best-effort] [--depth 1]
               [--wait-subscribers 1] [--timeout 10] [--interval 0]
               [--linger 0] [--domain 0]

Each --value (golden.py's value shape; floats may be "NaN"/"Infinity") is
written in order, --interval seconds apart, once --wait-subscribers readers
have matched (0: don't wait). Then it waits until every reliable reader has
acknowledged the samples, and stays --linger seconds more (a transient-local
writer serves late joiners only while it exists). stderr gets JSON event
lines ("ready", "matched", "written", "acked"); exit 1 if no reader matched
or acknowledged within --timeout, 2 on bad usage.
"""

import argparse
import json
import sys
import time

from peer_common import dds_topic_name, dumps
import ros2dds as r  # sets CYCLONEDDS_URI before any DDS entity exists

from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


def event(kind: str, **fields):
    line = {"event": kind}
    line.update(fields)
    print(dumps(line), file=sys.stderr, flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="publish ROS 2 samples given as JSON")
    ap.add_argument("--topic", required=True)
    ap.add_argument("--type", required=True, help="PoseStamped | Bool | Path | Odometry")
    ap.add_argument("--value", action="append", required=True, help="JSON value; repeat for more samples")
    ap.add_argument("--durability", choices=("volatile", "transient-local"), default="volatile")
    ap.add_argument("--reliability", choices=("reliable", "best-effort"), default="reliable")
    ap.add_argument("--depth", type=int, default=1)
    ap.add_argument("--wait-subscribers", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=10.0)
    ap.add_argument("--interval", type=float, default=0.0)
    ap.add_argument("--linger", type=float, default=0.0)
    ap.add_argument("--domain", type=int, default=0)
    args = ap.parse_args(argv)
    try:
        dtype = r.lookup_type(args.type)
    except KeyError:
        ap.error(f"unknown --type {args.type!r}")
    short = r.ROS_NAMES.get(args.type, args.type)
    samples = []
    for i, text in enumerate(args.value):
        try:
            samples.append(r.from_value(short, json.loads(text)))
        except (ValueError, KeyError, TypeError) as e:
            ap.error(f"--value #{i + 1}: not a {short} value: {e!r}")

    topic_name = dds_topic_name(args.topic)
    dp = DomainParticipant(args.domain)
    q = r.qos(reliable=args.reliability == "reliable", depth=args.depth,
              transient_local=args.durability == "transient-local")
    writer = DataWriter(dp, Topic(dp, topic_name, dtype), qos=q)
    event("ready", topic=topic_name, type_name=dtype.__idl_typename__, qos=r.describe_qos(q))

    deadline = time.monotonic() + args.timeout
    while writer.get_publication_matched_status().current_count < args.wait_subscribers:
        if time.monotonic() > deadline:
            event("timeout", waiting_for="subscribers",
                  matched=writer.get_publication_matched_status().current_count)
            return 1
        time.sleep(0.01)
    event("matched", count=writer.get_publication_matched_status().current_count)

    for i, s in enumerate(samples):
        if i and args.interval > 0:
            time.sleep(args.interval)
        writer.write(s)
        event("written", index=i)

    left = max(deadline - time.monotonic(), 0.001)
    if args.reliability == "reliable" and not writer.wait_for_acks(duration(seconds=left)):
        event("timeout", waiting_for="acks")
        return 1
    event("acked")
    if args.linger > 0:
        time.sleep(args.linger)
    return 0


if __name__ == "__main__":
    sys.exit(main())
