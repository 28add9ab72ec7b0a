"""
rosbag2 bags without a ROS graph: recording, reading, open- and closed-loop replay.

Uses rosbags (pure Python, MCAP and SQLite3 storage) and its Jazzy typestore for the message
definitions; nothing here imports rclpy. See doc/bags.md.
"""
