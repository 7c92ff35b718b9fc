"""probavoid in the ROS 2 world, without a ROS install (the ``ros`` extra).

- :mod:`probavoid.ros.messages`: ROS 2 messages (rosbags' Jazzy type store, the people
  tracker's ``spencer_tracking_msgs``) and their conversions to and from planner arrays.
- :mod:`probavoid.ros.bag`: episodes as rosbag2 (MCAP) directories, and replaying a bag's
  people and odometry through a planner into a new bag (docs/rosbag.md).
- :mod:`probavoid.ros.foxglove_scene`: an episode as a Foxglove MCAP file of scene updates
  (the ``foxglove`` extra).
- :mod:`probavoid.ros.wire`: rmw_zenoh's wire format (key expressions, the attachment,
  liveliness tokens, the session's configuration).
- :mod:`probavoid.ros.config`, :mod:`probavoid.ros.node`: ``probavoid ros run`` — a planner
  as a ROS 2 node over Zenoh (docs/ros.md).
- :mod:`probavoid.ros.demo`: ``probavoid ros demo`` — the node and a simulated robot on
  localhost.
"""
