"""flexwing_ros: a virtual wind tunnel for very flexible wings, as a ROS 2 node graph.

The numerical core (:mod:`flexwing_ros.core`) is pure numpy/scipy; the nodes, transports and bag
tools wrap it. See docs/architecture.md.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
