"""Packaging for flexwing_ros: an ament_python ROS 2 package that also installs with pip."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "flexwing_ros"

# One console script per node, for `ros2 run flexwing_ros flexwing_<node>` and the launch file.
NODES = ("tunnel", "gust_generator", "aero", "structure", "fbg_interrogator", "adxl345", "sdt", "viz")
NODE_SCRIPTS = [f"flexwing_{n} = {PACKAGE}.nodes.{n}:main" for n in NODES]

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Virtual wind tunnel for very flexible wings: strain-based beam + UVLM as a ROS 2 node graph",
    license="Apache-2.0",
    python_requires=">=3.10",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    include_package_data=True,
    package_data={PACKAGE: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/msg_defs/flexwing_msgs/msg", glob("msg_defs/flexwing_msgs/msg/*.msg")),
    ],
    install_requires=[
        "numpy>=1.26,<3",
        "scipy>=1.11,<2",
        "rosbags>=0.10.4,<0.12",
        "mcap>=1.1,<2",
        "PyYAML>=6.0,<7",
        "matplotlib>=3.8,<4",
        # The dds transport calls cyclonedds internals (transport/dds/cyclone_adapter.py), read and
        # tested against 11.0.0 and 11.0.1 only; 0.10.x lacks the mask argument of ddspy_take.
        "cyclonedds>=11.0,<11.1",
        "threadpoolctl>=3.1,<4",  # one BLAS thread per solver process (run.blas_threads, flexwing_ros/blas.py)
        "numba>=0.61,<0.70",  # compiled kernels: UVLM Biot-Savart and beam kinematics (docs/uvlm.md, docs/beam.md)
        "foxglove-sdk>=0.30,<0.31",  # `flexwing run --live`: the Foxglove WebSocket server
        # campaigns (flexwing campaign, docs/campaigns.md): Dask's distributed scheduler, Parquet tables
        "dask[distributed]>=2024.8",
        "pyarrow>=15",
    ],
    extras_require={
        "test": [
            "pytest>=8,<10",
            "pytest-timeout>=2.2,<3",
            "pytest-xdist>=3.5,<4",
            "mcap-ros2-support>=0.5,<1",
            "jsonschema>=4,<5",  # checks `flexwing config schema --format json` is a valid JSON Schema
            # a colcon workspace finds flexwing_ros and flexwing_msgs (test/nodes/test_colcon.py):
            # colcon-core and the extensions a ROS 2 install brings (crawl, package.xml, list/graph)
            "colcon-core>=0.15,<1",
            "colcon-recursive-crawl>=0.2,<1",
            "colcon-ros>=0.4,<1",
            "colcon-package-information>=0.3,<1",
            "websockets>=12",  # the WebSocket client of the --live test
        ],
    },
    zip_safe=True,
    entry_points={
        "console_scripts": [f"flexwing = {PACKAGE}.cli:main", *NODE_SCRIPTS],
    },
)
