"""A node that writes how many threads the BLAS libraries of its process may use (test helper).

It lives in a module of its own so that dds node processes can import it by name.
"""

from __future__ import annotations

import json
from pathlib import Path

from flexwing_ros.blas import blas_thread_counts
from flexwing_ros.transport.api import LOCKSTEP, Context, Node


class BlasProbe(Node):
    """On its first /clock message, appends ``{library file: threads}`` as a JSON line to ``out``."""

    def __init__(self, context: Context, out: str) -> None:
        super().__init__("blas_probe", context)
        self.out = Path(out)
        self.seen = False
        self.create_subscription("rosgraph_msgs/msg/Clock", "/clock", self.on_clock, LOCKSTEP)

    def on_clock(self, msg: object) -> None:
        if not self.seen:  # once, while the graph runs
            self.seen = True
            with self.out.open("a") as f:
                f.write(json.dumps(blas_thread_counts()) + "\n")
