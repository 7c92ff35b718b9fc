"""probavoid in the ROS 2 world, without a ROS install (the ``ros`` extra).

- :mod:`probavoid.ros.messages`: ROS 2 messages (rosbags' Jazzy type store, the people
  tracker's ``spencer_tracking_msgs``) and their conversions to and from planner arrays.
"""
