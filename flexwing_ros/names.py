"""Names shared by the config schema, the transports and the command line (a leaf: it imports nothing)."""

#: The node transports: in-process (deterministic), Cyclone DDS (a process per node), rclpy.
TRANSPORTS = ("inproc", "dds", "ros")

__all__ = ["TRANSPORTS"]
