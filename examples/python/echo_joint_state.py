"""Print the hand's joint state as it arrives (the Python twin of `handsync bus echo`).

    python examples/python/echo_joint_state.py --count 5 [--connect tcp/127.0.0.1:7447] [--hand left]

With --json, prints one JSON object per message and registers a liveliness token first
(handsync/<hand>/alive/python/<pid>), so a test can wait for it.
"""

import argparse
import json
import os
import sys
import time

import zenoh
from google.protobuf.json_format import MessageToDict

import handsync_proto


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--connect", action="append", help="endpoint(s), default tcp/127.0.0.1:7447")
    ap.add_argument("--hand", default="left")
    ap.add_argument("--count", type=int, default=10)
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    v1 = handsync_proto.load()
    key = f"handsync/{args.hand}/joints/state"
    with zenoh.open(handsync_proto.zenoh_config(connect=args.connect)) as session:
        sub = session.declare_subscriber(key)
        token = session.liveliness().declare_token(f"handsync/{args.hand}/alive/python/{os.getpid()}")
        received, deadline = 0, time.monotonic() + args.timeout
        while received < args.count and time.monotonic() < deadline:
            sample = sub.try_recv()
            if sample is None:
                time.sleep(0.002)
                continue
            msg = v1.JointState()
            try:
                msg.ParseFromString(sample.payload.to_bytes())
            except Exception as e:  # a bad payload is reported and skipped, never fatal
                print(f"undecodable payload on {sample.key_expr}: {e}", file=sys.stderr)
                continue
            received += 1
            if args.json:
                print(json.dumps(MessageToDict(msg, preserving_proto_field_name=True)), flush=True)
            else:
                q = ", ".join(f"{x:+.3f}" for x in msg.position[:4])
                print(f"seq {msg.header.sequence} from {msg.header.source}: index q = [{q}] ...", flush=True)
        token.undeclare()
    return 0 if received >= args.count else 1


if __name__ == "__main__":
    sys.exit(main())
