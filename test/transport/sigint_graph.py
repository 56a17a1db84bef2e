"""Runs a long toy graph on dds; prints the node pids once it is running (for the SIGINT test)."""

import multiprocessing
import signal
import sys

from flexwing_ros.errors import TransportError
from flexwing_ros.transport.runner import run_graph
from flexwing_ros.transport.toy import TOY_GRAPH, toy_parameters


def main() -> int:
    # As the flexwing CLI does: KeyboardInterrupt on SIGINT even if started with SIGINT ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    announced = []

    def progress(sim: float, wall: float) -> None:
        if sim > 0 and not announced:
            announced.append(True)
            pids = sorted(p.pid for p in multiprocessing.active_children())
            print("RUNNING", *pids, flush=True)

    try:
        run_graph(TOY_GRAPH, "dds", parameters=toy_parameters(steps=10**7), progress=progress)
    except TransportError as exc:
        print(f"ERROR {exc}", flush=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
