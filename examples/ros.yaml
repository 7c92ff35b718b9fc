# probavoid ros run THIS_FILE — every key is optional; these are the defaults.
node:
  name: probavoid          # as `ros2 node list` shows it
  namespace: /
  domain_id: 0             # ROS_DOMAIN_ID
zenoh:
  mode: peer               # rmw_zenoh's nodes are peers of a router
  connect: [tcp/127.0.0.1:7447]    # where rmw_zenohd listens by default
  listen: [tcp/127.0.0.1:0]        # loopback only unless you name another endpoint
  tls: {}                  # passed to zenoh as transport/link/tls (e.g. root_ca_certificate)
topics:
  odom: /odom                          # nav_msgs/msg/Odometry, in frames.world
  people: /tracked_persons
  people_type: spencer_tracking_msgs/msg/TrackedPersons   # or geometry_msgs/msg/PoseArray
  goal: /goal_pose                     # geometry_msgs/msg/PoseStamped, in frames.world
  cmd_vel: /cmd_vel                    # geometry_msgs/msg/Twist in frames.base
  cmd_vel_stamped: false               # true: TwistStamped (Nav2's enable_stamped_cmd_vel)
  regions: /prediction_regions         # visualization_msgs/msg/MarkerArray; null: off
frames:
  world: odom
  base: base_link
rates:
  control_hz: 20           # watchdog: zero commands at this rate while inputs are stale
  regions_hz: 5
timeouts:                  # seconds without a message -> zero command
  odom: 0.5
  people: 0.5
goal:
  tolerance: 0.2           # metres: reached -> zero command
  workspace: {x: [-50, 50], y: [-50, 50]}   # goals outside are dropped
planner:
  name: predictive         # any of probavoid.available_planners()
  dt: 0.25                 # the planner's interval, seconds
  params: {}
robot:
  kinematics: unicycle     # holonomic | unicycle | diff-drive
  speed: 1.0               # m/s
  radius: 0.3              # m
  limits: {}               # e.g. {w_max: 1.0, a_max: 1.0}
people:
  radius: 0.3
  noise: 0.0               # the people tracker's accuracy, m (0: unknown)
