"""Generate and import the handsync.v1 protobuf modules from the repository's proto/ folder.

Usage:
    import handsync_proto
    v1 = handsync_proto.load()          # namespace with JointState, TaskGoal, ...
    msg = v1.JointState(); msg.ParseFromString(payload)

The code is generated with grpcio-tools' protoc into a cache folder next to this file the first
time (or when a .proto changed), so the Python side always matches the Rust side's contract.
"""

from __future__ import annotations

import importlib
import os
import sys
import types
from pathlib import Path

HERE = Path(__file__).resolve().parent
PROTO_ROOT = Path(os.environ.get("HANDSYNC_PROTO_DIR", HERE.parent.parent / "proto"))
GEN_DIR = Path(os.environ.get("HANDSYNC_PY_GEN_DIR", HERE / ".gen"))


def _protos() -> list[Path]:
    return sorted((PROTO_ROOT / "handsync" / "v1").glob("*.proto"))


def generate() -> Path:
    """Runs protoc (from grpcio-tools) when the generated code is missing or older than a .proto."""
    protos = _protos()
    if not protos:
        raise FileNotFoundError(f"no .proto files under {PROTO_ROOT}/handsync/v1")
    stamp = GEN_DIR / ".stamp"
    newest = max(p.stat().st_mtime for p in protos)
    if stamp.exists() and stamp.stat().st_mtime >= newest:
        return GEN_DIR
    from grpc_tools import protoc  # imported lazily: only needed to (re)generate

    GEN_DIR.mkdir(parents=True, exist_ok=True)
    args = ["protoc", f"-I{PROTO_ROOT}", f"--python_out={GEN_DIR}"] + [str(p) for p in protos]
    if protoc.main(args) != 0:
        raise RuntimeError(f"protoc failed on {PROTO_ROOT}")
    for d in (GEN_DIR / "handsync", GEN_DIR / "handsync" / "v1"):
        (d / "__init__.py").touch()
    stamp.touch()
    return GEN_DIR


def load() -> types.SimpleNamespace:
    """Every handsync.v1 message class in one namespace."""
    gen = generate()
    if str(gen) not in sys.path:
        sys.path.insert(0, str(gen))
    ns = types.SimpleNamespace()
    for p in _protos():
        mod = importlib.import_module(f"handsync.v1.{p.stem}_pb2")
        for name, desc in mod.DESCRIPTOR.message_types_by_name.items():
            setattr(ns, name, getattr(mod, name))
        for name, enum in mod.DESCRIPTOR.enum_types_by_name.items():
            setattr(ns, name, getattr(mod, name))
            for value in enum.values:  # proto3 enum values live at module level too
                setattr(ns, value.name, value.number)
    return ns


def zenoh_config(connect: list[str] | None = None, listen: list[str] | None = None, mode: str = "peer"):
    """A zenoh config like handsync's embedded default: loopback endpoints, no multicast."""
    import json

    import zenoh

    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    conf.insert_json5("connect/endpoints", json.dumps(connect if connect is not None else ["tcp/127.0.0.1:7447"]))
    conf.insert_json5("listen/endpoints", json.dumps(listen or []))
    conf.insert_json5("scouting/multicast/enabled", "false")
    return conf
