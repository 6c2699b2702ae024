#!/usr/bin/env python3
"""Golden CDR bytes for ROS 2 messages, from rosbags (an independent
implementation of the ROS 2 message definitions and of CDR).

Encode (default): stdin is a JSON list of {"type": ROS type name, "value":
{...}}; stdout is a JSON list of lowercase hex strings, one per input, each
the bytes of `typestore.serialize_cdr(msg, type)`: little endian, starting
with the 4-byte encapsulation header 00 01 00 00, no trailing padding.

    echo '[{"type":"std_msgs/msg/Bool","value":{"data":true}}]' | golden.py
    ["0001000001"]

Decode (--decode): stdin is a JSON list of {"type", "hex"}; stdout is a JSON
list of the decoded values, in the same shape encode reads ({"type",
"value"}), so the Rust side can check that rosbags reads its bytes as it
meant them. Up to 3 bytes of trailing CDR padding are accepted, as rosbags
does.

A value mirrors the ROS message by the ROS field names, nested:
header = {"stamp": {"sec", "nanosec"}, "frame_id"}, fixed arrays (an Odometry
covariance) and sequences are JSON lists. Every field must be given, and no
other. Non-finite floats are written as "NaN", "Infinity", "-Infinity" (JSON
has none); those strings, and Python's bare NaN/Infinity, are read as floats.

Types: geometry_msgs/msg/PoseStamped, std_msgs/msg/Bool, nav_msgs/msg/Path,
nav_msgs/msg/Odometry, and in fact any message type of the ROS 2 Jazzy type
store that rosbags ships.

Errors: exit status 2, one line on stderr naming the bad input and field,
e.g. "golden.py: input[1] (std_msgs/msg/Bool): value.data: expected a bool, got 1".
"""

import argparse
import json
import sys

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_typestore

from peer_common import NON_FINITE, dumps

STORE = Stores.ROS2_JAZZY
TYPESTORE = get_typestore(STORE)

INT_RANGES = {
    "int8": (-(2**7), 2**7 - 1), "uint8": (0, 2**8 - 1), "byte": (0, 2**8 - 1), "char": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1), "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1), "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1), "uint64": (0, 2**64 - 1),
}
FLOATS = {"float32", "float64"}
NUMPY_DTYPES = {
    "bool": np.bool_, "int8": np.int8, "uint8": np.uint8, "byte": np.uint8, "char": np.uint8,
    "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
    "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64,
}


class BadInput(Exception):
    pass


def describe(v) -> str:
    text = json.dumps(v, allow_nan=True) if not isinstance(v, (bytes, bytearray)) else repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


# --- JSON value -> rosbags message ----------------------------------------

def build_base(kind: str, bound: int, v, path: str):
    if kind == "bool":
        if not isinstance(v, bool):
            raise BadInput(f"{path}: expected a bool, got {describe(v)}")
        return v
    if kind == "string" or kind == "wstring":
        if not isinstance(v, str):
            raise BadInput(f"{path}: expected a string, got {describe(v)}")
        if "\x00" in v:
            raise BadInput(f"{path}: a ROS string cannot hold NUL")
        if bound and len(v.encode()) > bound:
            raise BadInput(f"{path}: string longer than its bound {bound}")
        return v
    if kind in FLOATS:
        if isinstance(v, str) and v in NON_FINITE:
            return NON_FINITE[v]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise BadInput(f"{path}: expected a number, got {describe(v)}")
        return float(v)
    if kind in INT_RANGES:
        if isinstance(v, bool) or not isinstance(v, int):
            raise BadInput(f"{path}: expected an integer ({kind}), got {describe(v)}")
        lo, hi = INT_RANGES[kind]
        if not lo <= v <= hi:
            raise BadInput(f"{path}: {v} is out of range for {kind}")
        return v
    raise BadInput(f"{path}: unsupported field type {kind}")


def build_field(desc, v, path: str):
    nodetype, detail = desc
    if nodetype == Nodetype.BASE:
        kind, bound = detail
        return build_base(kind, bound, v, path)
    if nodetype == Nodetype.NAME:
        return build_message(detail, v, path)
    if nodetype in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        sub, count = detail
        if not isinstance(v, list):
            raise BadInput(f"{path}: expected a list, got {describe(v)}")
        if nodetype == Nodetype.ARRAY and len(v) != count:
            raise BadInput(f"{path}: expected exactly {count} elements, got {len(v)}")
        if nodetype == Nodetype.SEQUENCE and count and len(v) > count:
            raise BadInput(f"{path}: more than the bound of {count} elements ({len(v)})")
        items = [build_field(sub, item, f"{path}[{i}]") for i, item in enumerate(v)]
        # rosbags keeps arrays and sequences of numbers as numpy arrays.
        if sub[0] == Nodetype.BASE and sub[1][0] in NUMPY_DTYPES:
            return np.array(items, dtype=NUMPY_DTYPES[sub[1][0]])
        return items
    raise BadInput(f"{path}: unsupported field node {nodetype}")


def build_message(typename: str, v, path: str):
    if typename not in TYPESTORE.fielddefs:
        raise BadInput(f"{path}: unknown message type {typename!r}")
    if not isinstance(v, dict):
        raise BadInput(f"{path}: expected an object for {typename}, got {describe(v)}")
    _, fields = TYPESTORE.fielddefs[typename]
    names = [name for name, _ in fields]
    extra = [k for k in v if k not in names]
    if extra:
        raise BadInput(f"{path}: unknown field {extra[0]!r} for {typename} (fields: {', '.join(names)})")
    kwargs = {}
    for name, desc in fields:
        if name not in v:
            raise BadInput(f"{path}: missing field {name!r} of {typename}")
        kwargs[name] = build_field(desc, v[name], f"{path}.{name}")
    return TYPESTORE.types[typename](**kwargs)


# --- rosbags message -> JSON value ----------------------------------------

def to_value(typename: str, msg):
    _, fields = TYPESTORE.fielddefs[typename]
    return {name: field_value(desc, getattr(msg, name)) for name, desc in fields}


def field_value(desc, v):
    nodetype, detail = desc
    if nodetype == Nodetype.BASE:
        kind = detail[0]
        if isinstance(v, np.generic):
            v = v.item()
        if kind in FLOATS:
            return float(v)
        return v
    if nodetype == Nodetype.NAME:
        return to_value(detail, v)
    sub = detail[0]
    if isinstance(v, np.ndarray):
        v = v.tolist()
    return [field_value(sub, item) for item in v]


# --- driver ---------------------------------------------------------------

def no_duplicates(pairs):
    out = {}
    for k, v in pairs:
        if k in out:
            raise BadInput(f"duplicate key {k!r} in the JSON input")
        out[k] = v
    return out


def item_label(i: int, item) -> str:
    t = item.get("type") if isinstance(item, dict) else None
    return f"input[{i}] ({t})" if isinstance(t, str) else f"input[{i}]"


def check_item(i: int, item, keys):
    if not isinstance(item, dict):
        raise BadInput(f"input[{i}]: expected an object with {' and '.join(map(repr, keys))}, got {describe(item)}")
    for k in keys:
        if k not in item:
            raise BadInput(f"{item_label(i, item)}: missing {k!r}")
    extra = [k for k in item if k not in keys]
    if extra:
        raise BadInput(f"{item_label(i, item)}: unknown key {extra[0]!r}")
    if not isinstance(item["type"], str) or item["type"] not in TYPESTORE.fielddefs:
        raise BadInput(f"input[{i}]: unknown message type {describe(item['type'])}")


def encode(items):
    out = []
    for i, item in enumerate(items):
        check_item(i, item, ("type", "value"))
        typename = item["type"]
        try:
            msg = build_message(typename, item["value"], "value")
        except BadInput as e:
            raise BadInput(f"{item_label(i, item)}: {e}") from None
        out.append(bytes(TYPESTORE.serialize_cdr(msg, typename)).hex())
    return out


def decode(items):
    out = []
    for i, item in enumerate(items):
        check_item(i, item, ("type", "hex"))
        typename, text = item["type"], item["hex"]
        if not isinstance(text, str):
            raise BadInput(f"{item_label(i, item)}: hex: expected a string, got {describe(text)}")
        try:
            raw = bytes.fromhex(text)
        except ValueError as e:
            raise BadInput(f"{item_label(i, item)}: hex: not hex ({e})") from None
        if len(raw) < 4:
            raise BadInput(f"{item_label(i, item)}: hex: {len(raw)} bytes, shorter than the encapsulation header")
        if raw[0] != 0 or raw[1] not in (0, 1):
            raise BadInput(f"{item_label(i, item)}: hex: encapsulation {raw[:2].hex()} is not CDR_BE (0000) or CDR_LE (0001)")
        try:
            msg = TYPESTORE.deserialize_cdr(raw, typename)
        except Exception as e:  # rosbags raises SerdeError, struct.error, ...
            raise BadInput(f"{item_label(i, item)}: rosbags cannot decode it: {e}") from None
        out.append({"type": typename, "value": to_value(typename, msg)})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--decode", action="store_true", help="decode {type, hex} items instead of encoding")
    args = ap.parse_args(argv)
    try:
        try:
            items = json.load(sys.stdin, object_pairs_hook=no_duplicates)
        except json.JSONDecodeError as e:
            raise BadInput(f"stdin is not JSON: {e}") from None
        if not isinstance(items, list):
            raise BadInput(f"stdin: expected a JSON list, got {describe(items)}")
        result = decode(items) if args.decode else encode(items)
    except BadInput as e:
        print(f"golden.py: {e}", file=sys.stderr)
        return 2
    sys.stdout.write(dumps(result) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
