"""The ROS bridge: the simulation as a ROS 1 node (``bulletrov ros``), its control modules on live topics
(``bulletrov control``), and ROS 1/2 bags of a run (written with rosbags, without ROS installed).

Only :mod:`bulletrov.ros.bridge` and :mod:`bulletrov.ros.control_node` import rospy (ROS 1 from Debian's
packages, see :mod:`bulletrov.ros.rosenv`); the rest is plain Python.
"""
