"""ROS 2 message types as plain DDS types, for the cyclonedds Python package.

A ROS 2 node on rmw_cyclonedds publishes `geometry_msgs/msg/PoseStamped` on
the DDS topic "rt/<name>" with the DDS type name
"geometry_msgs::msg::dds_::PoseStamped_", the ROS fields as struct members of
the same names, in the same order, serialized as XCDR1 (plain CDR). ROS
messages have no key, so the types below are unkeyed (`NO_KEY` topics).

Importing this module points CYCLONEDDS_URI at cyclonedds-loopback.xml beside
it unless the variable is already set (see that file for why), so it must be
imported before any DDS entity is created.
"""

import os
from dataclasses import dataclass, field
from pathlib import Path as _FsPath

HERE = _FsPath(__file__).resolve().parent
LOOPBACK_CONFIG = HERE / "cyclonedds-loopback.xml"

# Cyclone reads CYCLONEDDS_URI when the first domain is created, not at
# import, but setting it before the import keeps the order obvious.
if not os.environ.get("CYCLONEDDS_URI"):
    os.environ["CYCLONEDDS_URI"] = LOOPBACK_CONFIG.as_uri()

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl import types as t  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


# --- builtin_interfaces / std_msgs -----------------------------------------

@dataclass
class Time_(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Header_(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time_ = field(default_factory=Time_)
    frame_id: str = ""


@dataclass
class Bool_(IdlStruct, typename="std_msgs::msg::dds_::Bool_"):
    data: bool = False


# --- geometry_msgs ---------------------------------------------------------

@dataclass
class Point_(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@dataclass
class Quaternion_(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0
    w: t.float64 = 1.0


@dataclass
class Vector3_(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@dataclass
class Pose_(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point_ = field(default_factory=Point_)
    orientation: Quaternion_ = field(default_factory=Quaternion_)


@dataclass
class PoseStamped_(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header_ = field(default_factory=Header_)
    pose: Pose_ = field(default_factory=Pose_)


@dataclass
class PoseWithCovariance_(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose_ = field(default_factory=Pose_)
    covariance: t.array[t.float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Twist_(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3_ = field(default_factory=Vector3_)
    angular: Vector3_ = field(default_factory=Vector3_)


@dataclass
class TwistWithCovariance_(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist_ = field(default_factory=Twist_)
    covariance: t.array[t.float64, 36] = field(default_factory=lambda: [0.0] * 36)


# --- nav_msgs --------------------------------------------------------------

@dataclass
class Odometry_(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header_ = field(default_factory=Header_)
    child_frame_id: str = ""
    pose: PoseWithCovariance_ = field(default_factory=PoseWithCovariance_)
    twist: TwistWithCovariance_ = field(default_factory=TwistWithCovariance_)


@dataclass
class Path_(IdlStruct, typename="nav_msgs::msg::dds_::Path_"):
    header: Header_ = field(default_factory=Header_)
    poses: t.sequence[PoseStamped_] = field(default_factory=list)


# Short names and ROS names -> DDS type.
TYPES = {
    "PoseStamped": PoseStamped_,
    "Bool": Bool_,
    "Path": Path_,
    "Odometry": Odometry_,
}
ROS_NAMES = {
    "geometry_msgs/msg/PoseStamped": "PoseStamped",
    "std_msgs/msg/Bool": "Bool",
    "nav_msgs/msg/Path": "Path",
    "nav_msgs/msg/Odometry": "Odometry",
}


def lookup_type(name: str):
    short = ROS_NAMES.get(name, name)
    if short not in TYPES:
        raise KeyError(name)
    return TYPES[short]


# --- sample <-> JSON shape (the same shape golden.py reads and writes) -----

def to_value(sample):
    """IDL sample -> nested dict keyed by the ROS field names."""
    if isinstance(sample, IdlStruct):
        return {name: to_value(getattr(sample, name))
                for name in sample.__dataclass_fields__}
    if isinstance(sample, (list, tuple)):
        return [to_value(v) for v in sample]
    return sample


def header(sec: int, nanosec: int, frame_id: str) -> Header_:
    return Header_(stamp=Time_(sec=sec, nanosec=nanosec), frame_id=frame_id)


def now_header(frame_id: str, clock_ns: int) -> Header_:
    return header(clock_ns // 1_000_000_000, clock_ns % 1_000_000_000, frame_id)


def pose_from_value(p) -> Pose_:
    return Pose_(
        position=Point_(**{k: float(p["position"][k]) for k in "xyz"}),
        orientation=Quaternion_(**{k: float(p["orientation"][k]) for k in "xyzw"}),
    )


def pose_stamped_from_value(v) -> PoseStamped_:
    h = v["header"]
    return PoseStamped_(
        header=header(int(h["stamp"]["sec"]), int(h["stamp"]["nanosec"]), str(h["frame_id"])),
        pose=pose_from_value(v["pose"]),
    )


def from_value(short: str, v):
    """JSON shape -> IDL sample. Floats may be given as "NaN"/"Infinity"/"-Infinity"."""
    if short == "Bool":
        return Bool_(data=bool(v["data"]))
    if short == "PoseStamped":
        return pose_stamped_from_value(v)
    if short == "Path":
        h = v["header"]
        return Path_(header=header(int(h["stamp"]["sec"]), int(h["stamp"]["nanosec"]), str(h["frame_id"])),
                     poses=[pose_stamped_from_value(p) for p in v["poses"]])
    if short == "Odometry":
        h, p, tw = v["header"], v["pose"], v["twist"]
        return Odometry_(
            header=header(int(h["stamp"]["sec"]), int(h["stamp"]["nanosec"]), str(h["frame_id"])),
            child_frame_id=str(v["child_frame_id"]),
            pose=PoseWithCovariance_(
                pose=pose_from_value(p["pose"]),
                covariance=[float(c) for c in p["covariance"]]),
            twist=TwistWithCovariance_(
                twist=Twist_(linear=Vector3_(**{k: float(tw["twist"]["linear"][k]) for k in "xyz"}),
                             angular=Vector3_(**{k: float(tw["twist"]["angular"][k]) for k in "xyz"})),
                covariance=[float(c) for c in tw["covariance"]]),
        )
    raise KeyError(short)


# --- QoS -------------------------------------------------------------------

def qos(*, reliable: bool = True, depth: int = 1, transient_local: bool = False) -> Qos:
    """Reader/writer QoS in the ROS 2 vocabulary: reliability, keep-last depth,
    durability. Data representation is XCDR1 only, as rmw_cyclonedds sets it."""
    return Qos(
        Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100))
        if reliable else Policy.Reliability.BestEffort,
        Policy.History.KeepLast(depth),
        Policy.Durability.TransientLocal if transient_local else Policy.Durability.Volatile,
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


def describe_qos(q) -> dict:
    """The ROS-relevant parts of a (discovered) endpoint's QoS, as JSON."""
    out = {}
    for p in q:
        text = repr(p)  # e.g. "Policy.Durability.TransientLocal"
        if text.startswith("Policy.Reliability."):
            out["reliability"] = "best-effort" if "BestEffort" in text else "reliable"
        elif text.startswith("Policy.Durability."):
            kind = text[len("Policy.Durability."):]
            out["durability"] = {"Volatile": "volatile", "TransientLocal": "transient-local",
                                 "Transient": "transient", "Persistent": "persistent"}.get(kind, kind)
        elif text.startswith("Policy.History."):
            if "KeepLast" in text:
                out["history"] = "keep-last"
                out["depth"] = p.depth
            else:
                out["history"] = "keep-all"
    return out
