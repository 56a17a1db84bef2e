<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flexwing_ros</name>
  <version>0.1.0</version>
  <description>Virtual wind tunnel for very flexible wings: a geometrically exact strain-based beam
    coupled with the unsteady vortex lattice method, an emulated test rig (gust generator, FBG
    interrogator, ADXL345, strain-displacement transformation), as a ROS 2 node graph.</description>
  <maintainer email="maintainers@users.noreply.github.com">flexwing_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>flexwing_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <!-- the wing drawn in 3-D: /wing/markers and the sensor frames on /tf, /tf_static -->
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- record:=true in launch/tunnel.launch.py: ros2 bag record -s mcap -->
  <exec_depend>ros2bag</exec_depend>
  <exec_depend>rosbag2_storage_mcap</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- rosdep installs this key with pip -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- No rosdep key: install with pip, at the versions setup.py gives (`pip install -e .` does it).
       pip: mcap>=1.1,<2
       pip: cyclonedds>=11.0,<11.1  (the Python binding; the dds transport reads its internals)
       pip: threadpoolctl>=3.1,<4
       pip: foxglove-sdk  (the live view of a run over the Foxglove WebSocket protocol)
       pip: dask[distributed]  (flexwing campaign and the parallel analyses: Dask's scheduler)
       pip: pyarrow  (a campaign's results table, results.parquet)
  -->

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-jsonschema</test_depend>
  <!-- pip: pytest-timeout, pytest-xdist, mcap-ros2-support, colcon-core and its extensions (setup.py extras "test") -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
