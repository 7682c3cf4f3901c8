"""Send a task goal to the controller (z^d and a name), as a Python user scripts it.

    python examples/python/publish_task_goal.py --z 0.8 --name grasp [--repeat 20 --period 0.05]
"""

import argparse
import sys
import time

import zenoh

import handsync_proto


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--connect", action="append", help="endpoint(s), default tcp/127.0.0.1:7447")
    ap.add_argument("--hand", default="left")
    ap.add_argument("--z", type=float, default=1.0, help="z^d in [0, 1]")
    ap.add_argument("--name", default="grasp")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--period", type=float, default=0.05)
    args = ap.parse_args()
    if not 0.0 <= args.z <= 1.0:
        print("--z must lie in [0, 1]", file=sys.stderr)
        return 2

    v1 = handsync_proto.load()
    key = f"handsync/{args.hand}/task/goal"
    with zenoh.open(handsync_proto.zenoh_config(connect=args.connect)) as session:
        pub = session.declare_publisher(key)
        for seq in range(1, args.repeat + 1):
            goal = v1.TaskGoal(z_desired=args.z, name=args.name)
            goal.header.sequence = seq
            goal.header.stamp_ns = time.time_ns()
            goal.header.source = "python/publish_task_goal"
            goal.header.clock = v1.CLOCK_WALL
            pub.put(goal.SerializeToString())
            time.sleep(args.period)
    return 0


if __name__ == "__main__":
    sys.exit(main())
