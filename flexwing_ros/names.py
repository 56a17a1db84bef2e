"""Names shared by the config schema, the transports and the command line (a leaf: it imports nothing)."""

#: The node transports: in-process (deterministic), Cyclone DDS (a process per node), rclpy.
TRANSPORTS = ("inproc", "dds", "ros")

#: The tunnel graph's nodes, in start order (a config leaves out those it has no section for).
TUNNEL_NODES = ("tunnel", "gust_generator", "aero", "structure", "fbg_interrogator", "sdt", "adxl345", "viz")

#: ``run.dds.containers`` by default: the coupled loop in one process, everything that only
#: observes it (the rig's instruments, the 3-D view) in a second (docs/transports.md).
DDS_CONTAINERS = (("tunnel", "gust_generator", "aero", "structure"), ("fbg_interrogator", "sdt", "adxl345", "viz"))

__all__ = ["DDS_CONTAINERS", "TRANSPORTS", "TUNNEL_NODES"]
