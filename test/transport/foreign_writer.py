"""A writer outside any graph: publishes /clock on $FLEXWING_DDS_DOMAIN every 20 ms until killed
(stands in for a second graph sharing the domain, for the launcher's refusal test)."""

import time

from flexwing_ros import msgs
from flexwing_ros.transport.api import LOCKSTEP
from flexwing_ros.transport.dds import DdsSettings, Participant, pad_payload


def main() -> None:
    from flexwing_ros.transport.dds.cyclone_adapter import raw_write

    part = Participant(DdsSettings())
    writer = part.writer("/clock", "rosgraph_msgs/msg/Clock", LOCKSTEP)
    write = raw_write(writer)
    print("WRITING", flush=True)
    i = 0
    while True:
        clock = msgs.make("rosgraph_msgs/msg/Clock", clock=msgs.time_msg(1000.0 + i))
        write(pad_payload(msgs.serialize(clock, "rosgraph_msgs/msg/Clock")), i)
        i += 1
        time.sleep(0.02)


if __name__ == "__main__":
    main()
