"""Helpers shared by the ROS 2 test peers that need neither cyclonedds nor rosbags.

JSON and non-finite floats: JSON has no NaN or infinity, and serde_json refuses
Python's `NaN` extension, so every peer writes a non-finite float as one of the
strings "NaN", "Infinity", "-Infinity", and reads those strings (and Python's
bare NaN/Infinity literals) back as floats where a float is expected.
"""

import json
import math

NON_FINITE = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


def float_to_json(v: float):
    if math.isnan(v):
        return "NaN"
    if math.isinf(v):
        return "Infinity" if v > 0 else "-Infinity"
    return v


def jsonable(obj):
    """Replace non-finite floats (recursively) by their string names."""
    if isinstance(obj, float):
        return float_to_json(obj)
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    return obj


def dumps(obj) -> str:
    # allow_nan=False: a non-finite float that slipped through is a bug here.
    return json.dumps(jsonable(obj), allow_nan=False, separators=(",", ":"))


def dds_topic_name(name: str) -> str:
    """ROS 2 topic name -> DDS topic name as rmw_cyclonedds spells it.

    "/r1/odom" -> "rt/r1/odom"; a name already starting with "rt/" is kept.
    """
    if name.startswith("rt/"):
        return name
    return "rt/" + name.strip("/")


def ros_join(namespace: str, *parts: str) -> str:
    """Join a ROS namespace ("/r1", "r1", "/", "") and relative names into
    an absolute ROS name: ros_join("/r1", "paracord/goal") == "/r1/paracord/goal"."""
    segs = [s for s in namespace.strip("/").split("/") if s]
    for p in parts:
        segs.extend(s for s in p.strip("/").split("/") if s)
    return "/" + "/".join(segs)
