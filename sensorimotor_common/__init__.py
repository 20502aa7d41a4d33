"""Conventions shared by every node of the package.

``topics``      every topic name, its message type and its QoS, in one place.
``conversions`` ROS messages to numpy arrays and back (the cv_bridge stand-in, SDRs).
``bags``        rosbag2 (MCAP) writing, reading and crash salvage.

Only this package and the node modules import ROS message packages; the algorithm cores
(``htm_core`` and the pure parts of each system) never do.
"""
