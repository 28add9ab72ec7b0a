"""
Topic names, message types and QoS of the nodes, in one place (nodes, tests, bags).

Relative names resolve in the node's namespace (``/`` by default); ``~/x`` names resolve to
``/<node name>/x``, so the planner's internals are ``/planner/opinion`` and so on.
"""

MOCAP_PREFIX = '/vrpn_mocap'
"""vrpn_mocap publishes ``<prefix>/<body>/pose`` (geometry_msgs/PoseStamped)."""

MOCAP_FRAME = 'world'
"""Frame of the mocap poses (ENU, z up)."""

ROBOT_BODY = 'friwalk'
"""Default mocap body name of the walker."""

CMD_VEL = 'cmd_vel'
"""Motion command: geometry_msgs/TwistStamped (linear.x [m/s], angular.z [rad/s])."""

STEERING = 'steering_angle'
"""FriWalk front steering angle: std_msgs/Float64 [rad], positive to the left."""

GOAL = 'goal_pose'
"""Goal: geometry_msgs/PoseStamped in the mocap frame (RViz, Foxglove, the simulator)."""

GOAL_CANCEL = 'goal_cancel'
"""std_msgs/Empty: cancel the goal in force (zero command, then idle: 'no_goal'); a NaN
goal_x or goal_y set at run time does the same."""

OPINION = '~/opinion'
"""std_msgs/Float64: opinion z (> 0: the robot passes moving to its left)."""

ATTENTION = '~/attention'
"""std_msgs/Float64: attention u [-]."""

ROTATION_SENSE = '~/rotation_sense'
"""std_msgs/Int8: rotation sense gamma of the attended vortex (+1/-1, 0 when none)."""

ATTENDED = '~/attended'
"""std_msgs/String: mocap body name of the attended human ('' when none)."""

RHO = '~/rho'
"""std_msgs/Float64MultiArray: oval level rho_i per tracked human (> 0: robot inside);
the single dimension's label lists the body names, comma-separated, in the same order."""

K_REP = '~/k_rep'
"""std_msgs/Float64: repulsion gain used this step [-]."""

REASON = '~/reason'
"""std_msgs/String: the stage that decided this step's command (PlannerLoop's Tick.decided_by:
'field', 'side:...', 'filter:...', or 'loop:<hold reason>' such as 'loop:human_too_close')."""

OVALS = '~/ovals'
"""visualization_msgs/MarkerArray: limit cycle of each tracked human, in the mocap frame."""

DIAGNOSTICS = '/diagnostics'
"""diagnostic_msgs/DiagnosticArray."""

CLOCK = '/clock'
"""rosgraph_msgs/Clock, published by the simulator when it runs on simulated time."""

SIM_METRICS = '~/metrics'
"""std_msgs/String (JSON) from the simulator, once at the end (transient local):
the core's metrics of the run plus scenario, duration and done reason."""


def mocap_topic(body, prefix=MOCAP_PREFIX):
    """Topic of a mocap body: ``<prefix>/<body>/pose``."""
    return f"{prefix.rstrip('/')}/{body}/pose"


def resolved(name, node_name):
    """Resolve the name of a planner/simulator topic in the root namespace (``~/`` expanded)."""
    if name.startswith('~/'):
        return f'/{node_name}/{name[2:]}'
    return name if name.startswith('/') else '/' + name


def sensor_qos(depth=5):
    """Best-effort, volatile, keep-last QoS of vrpn_mocap (rclpy's sensor-data profile)."""
    from rclpy.qos import qos_profile_sensor_data, QoSProfile
    return QoSProfile(history=qos_profile_sensor_data.history, depth=depth,
                      reliability=qos_profile_sensor_data.reliability,
                      durability=qos_profile_sensor_data.durability)


def reliable_qos(depth=10):
    """Reliable, volatile, keep-last QoS (commands, internals)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)


def latched_qos():
    """Reliable, transient-local, depth 1: a late subscriber still gets the last message."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def mocap_qos(kind, depth=5):
    """Return the QoS of the mocap poses: 'sensor_data' (default, as vrpn_mocap) or 'reliable'."""
    if kind == 'sensor_data':
        return sensor_qos(depth)
    if kind == 'reliable':
        return reliable_qos(depth)
    raise ValueError(f"mocap_qos must be 'sensor_data' or 'reliable', not {kind!r}")
