# Parameters of the `planner` node (ros2 run friwalk_socnav planner --ros-args
#   --params-file config/planner.yaml); `planner --help` lists them, `replay --params` reads
# this file through the same checks. Core values: the paper's where it gives them, the
# package defaults otherwise; units in brackets. Written by
# `python -m friwalk_socnav.ros.planner_yaml` from friwalk_socnav/loop/params.py (node) and
# friwalk_socnav/core/params.py (core): edit those, then rerun it.
planner:
  ros__parameters:
    # --- node: inputs, rate, timeouts, safety (friwalk_socnav/loop/params.py)
    robot_body: friwalk  # mocap body name of the walker
    robot_topic: ''  # robot PoseStamped topic ('' = <mocap_prefix>/<robot_body>/pose)
    mocap_prefix: /vrpn_mocap  # prefix of the vrpn_mocap topics
    human_bodies: []  # mocap body names of the humans (topics <mocap_prefix>/<body>/pose)
    human_topics: []  # further human PoseStamped topics (body name = the topic)
    discover_humans: true  # also track every other body that appears as...
    ignore_bodies: [friwalk]  # mocap bodies discovery never takes as humans (props, other...
    agent_bodies: []  # tracked bodies that are agents sharing their opinion z on...
    agent_opinion_topic: /{body}/opinion  # std_msgs/Float64 topic of an agent's opinion...
    frame_id: world  # frame of the poses and the goal ('' accepts any)
    goal_frames: [world, map]  # further frames a goal_pose may be in, taken as frame_id (RViz's...
    base_frame: base_link  # frame_id of the TwistStamped command
    mocap_qos: sensor_data  # QoS of the pose subscriptions: 'sensor_data' (best effort, as...
    rate_hz: 50.0  # control rate [Hz]
    trigger: timer  # 'timer': step at rate_hz; 'pose': step on each robot pose (the timer still...
    # goal_x: 0.0  # goal x in the mocap frame (NaN: wait for goal_pose) [m]
    # goal_y: 0.0  # goal y in the mocap frame (NaN: wait for goal_pose) [m]
    stamped: true  # publish cmd_vel as TwistStamped (else Twist)
    command_heartbeat: false  # publish a command every tick, goal or not; false: while a goal...
    stale_timeout: 0.2  # robot pose older than this is not used; a human seen longer ago is... [s]
    human_timeout: 1.0  # a human not seen for this long is dropped once its memory disc is... [s]
    human_memory_speed: 1.5  # walking-speed bound: a human not seen is remembered within... [m/s]
    human_max_speed: 3.0  # a human pose farther from the last than this speed allows is a... [m/s]
    future_tolerance: 0.5  # a pose stamped more than this after the node clock is rejected... [s]
    stop_distance: 0.5  # a tracked human closer than this ahead of the robot (or at its... [m]
    warn_period: 2.0  # at most one warning of a kind per period [s]
    marker_rate_hz: 5.0  # rate of the oval markers (0: off) [Hz]
    max_dt: 0.2  # longest controller step after a pause [s]
    executor: events  # executor of the process: 'single' (SingleThreadedExecutor) or 'events'...
    human_intake: tick  # 'tick': each tick takes the poses waiting for each human; 'callback'...
    # --- opinion and attention (the paper, Sec. II-A)
    d_r: 1.5  # opinion damping d_r [1/s]
    alpha_r: 100.0  # opinion self-reinforcement alpha_r
    gamma_r: 100.0  # weight gamma_r of the human's perceived opinion z_hat
    b_r: 0.0  # opinion bias b_r (> 0 favours passing by moving left)
    u_min: 0.0  # minimum (resting) attention u_min
    u_max: 1.5  # maximum attention u_max
    R_r: 3.0  # critical distance R_r: attention half-way at chi = R_r kappa [m]
    n: 7.0  # Hill exponent n of the attention function
    tau_u: 1.0  # attention time constant tau_u [s]
    z_hat_max: 3.0  # clip of the perceived human opinion |z_hat|
    cue: tan  # perceived opinion z_hat = tan(eta) (paper) or sin(eta)
    attention_mode: distance  # attention driven by distance (paper) or by time to collision...
    z_initial: 0.0  # opinion after a reset (a tiny value breaks exact symmetry in simulation)
    gamma_c: 50.0  # two-agent mode: weight gamma_c > 0 of the other agent's opinion
    # --- oval limit cycle and vortex field (the paper, Sec. II-B)
    b1: 3.5  # major semi-axis b1 of the oval, along its axis (the paper: 2.5) [m]
    epsilon: 0.5  # axis ratio epsilon = b2 / b1
    nu: 0.5  # oval deformation nu (0: ellipse; > 0: wide end at the human) [1/m]
    alpha1: 0.3  # feedback gain alpha1 along the major axis (the paper: 0.5)
    alpha2: 5.0  # feedback gain alpha2 along the minor axis
    x_t: 1.75  # shift x_t of the oval's centre from the human along the axis, toward the... [m]
    scaling: boldrer  # field magnitude: 'boldrer' k_rep (1 - D) f/|f|, fading on the limit...
    size_from_attention: false  # two-agent mode: the oval grows with attention u, b1 (0.6 + 0.4...
    frame: held  # 'held': axis and sense fixed when the robot enters the oval (Boldrer)...
    lookahead_time: 4.5  # a held oval is lengthened until its tip lies this much relative... [s]
    axis: relative_velocity  # held axis chosen at entry: 'relative_velocity', 'path' (back...
    # --- controller (the paper, Sec. III, and the baselines of its Table I)
    preset: default  # starting point of the other values: 'default' (this package), 'paper'...
    method: proposed  # 'proposed' (opinion + ovals), 'opinion' (opinion dynamics only) or...
    k_att: 0.75  # attraction gain k_att (constant pull of the cone potential)
    k_u: 4.0  # repulsion per unit attention: k_rep = k_0 + k_u u
    k_0: 8.0  # repulsion floor k_0 inside an oval (0 is the paper)
    k_theta: 5.0  # heading gain: omega = sat(k_theta wrap(theta_d - theta)) [1/s]
    hold_in_oval: true  # keep attending a human who leaves the field of view while the robot is...
    fov_half_angle: 1.0471975511965976  # half-angle of the field of view in which a human... [rad]
    k_r: 1.5  # opinion-only baseline: heading gain k_r [1/s]
    beta_r: 0.7853981633974483  # opinion-only baseline: deviation angle beta_r [rad]
    attention_range: 8.0  # farthest human attended by the opinion-only baseline, and by the... [m]
    attend: in_view  # whom the opinion is about: 'in_view' (most urgent in view) or 'in_oval'...
    vortex_bound: 0.99  # bound on the summed vortex fields, |sum F_rep| <= vortex_bound k_att...
    hold_sense: true  # fix each held oval's rotation sense when its vortex first acts
    vortex_while_closing: true  # a vortex acts only while its human is closing in (the distance...
    velocity_compensation: 0.5  # share lambda of a moving human's velocity added where its...
    lane_push_share: 0.0  # share kept of a vortex's push along a moving human's walking...
    velocity_filter_tau: 1.0  # time constant of the low-pass filter on each human's... [s]
    safety: legacy  # last safety stage: 'legacy' (core/guard.py), 'filter' or 'filter_line'...
    safety_clearance: 0.7  # clearance the last safety stage keeps from every human (the... [m]
    safety_horizon: 2.5  # prediction horizon of the last safety stage [s]
    guard_growth_gain: 0.5  # the guard widens its clearance by min(gain r t, guard_growth_cap)...
    guard_growth_cap: 0.5  # largest widening of the clearance guard for a human whose... [m]
    guard_growth_max_humans: 2  # the guard widens its clearance only while at most this many...
    prediction_error_lag: 2.0  # age of the constant-velocity prediction checked against... [s]
    prediction_error_window: 3.0  # how long a human's largest prediction error is remembered [s]
    conflict_clearance: 1.2  # a human whose oval holds the robot gets a vortex only while... [m]
    yield_heading_spread: 0.3  # the yield speed (with 'filter_line': the filter's... [rad]
    yield_stop: true  # when no speed keeps the yield clearance, stand still where standing...
    plan_clearance: 0.9  # with several humans, the speed plan's clearance over plan_horizon... [m]
    plan_horizon: 4.0  # prediction horizon of the goal-line plan: conflict test, yield... [s]
    plan_wait_horizon: 10.0  # horizon over which the speed plan judges waiting (each cap... [s]
    plan_wait_error_rate: 0.1  # the speed plan waits only while every human in reach kept... [m/s]
    plan_min_humans: 2  # the speed plan runs only while at least this many humans are tracked
    vortex_for: attended  # with conflict_clearance > 0, whose vortex acts: 'attended' (one) or...
    entry_side_offset: 0.2  # entering the attended oval this far to one side, its held... [m]
    behind_feedback_share: 0.5  # share of the alpha2 feedback kept while passing a crossing...
    unattended_sense: behind  # rotation sense of a vortex the opinion is not about: 'behind'...
    v_max: 0.5  # cruise speed (FriWalk walking speed) [m/s]
    v_min: 0.1  # least forward speed while not at the goal (the front-steered walker... [m/s]
    omega_max: 1.0  # turn-rate limit [rad/s]
    heading_slowdown: 0.5  # speed factor max(cos(heading error), 0)^p: exponent p (0 disables)
    goal_tolerance: 0.15  # distance to the goal at which the robot stops [m]
    slowdown_radius: 0.8  # distance to the goal below which speed ramps down [m]
    steering_turn_limit: true  # limit the turn rate to v tan(steering_max) / L, what the...
    wheelbase: 0.6  # FriWalk wheelbase L (front steered wheels to rear axle) [m]
    steering_max: 1.0  # front steering angle limit delta_max [rad]
