"""A second toy graph on $FLEXWING_DDS_DOMAIN (for the test of two graphs on one domain): prints
the launcher's one-line refusal, as the CLI does, and exits with the error's status."""

import sys

from flexwing_ros.errors import FlexwingError
from flexwing_ros.transport.runner import run_graph
from flexwing_ros.transport.toy import TOY_GRAPH, toy_parameters


def main() -> int:
    try:
        run_graph(TOY_GRAPH, "dds", parameters=toy_parameters(steps=50), timeout=60)
    except FlexwingError as exc:
        print(f"flexwing: error: {exc}", file=sys.stderr, flush=True)
        return exc.exit_code
    print("RAN", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
