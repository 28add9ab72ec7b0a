# Parameters of the `simulator` node (ros2 run friwalk_socnav simulator --ros-args
#   --params-file config/simulator.yaml; sim.launch.py loads it and sets scenario,
# real_time_factor and bag_path from its arguments). `simulator --help` lists them. Written by
# `python -m friwalk_socnav.ros.simulator_yaml` from friwalk_socnav/ros/simulator_node.py
# (simulator_parameters): edit that, then rerun it.
simulator:
  ros__parameters:
    scenario: head_on  # scenario: a file name from config/scenarios (with or without .yaml) or...
    mocap_prefix: /vrpn_mocap  # prefix of the mocap topics
    frame_id: world  # frame_id of the published poses
    mocap_qos: sensor_data  # QoS of the pose publishers: 'sensor_data'... {sensor_data|reliable}
    mocap_rate_hz: 120.0  # mocap rate = simulation step rate [Hz] [1, 2000]
    real_time_factor: 1.0  # simulated seconds per wall-clock second [0.01, 100]
    publish_clock: true  # run on simulated time and publish /clock (else stamp with the wall...
    noise_std: 0.0  # std of the position noise of the poses [m] [0, 1]
    sway_amplitude: 0.0  # amplitude of each human's gait sway across its walking... [0, 1]
    sway_frequency: 0.9  # stride frequency of the gait sway [Hz] [0.01, 10]
    yaw_noise_std: 0.0  # std of the heading noise of the poses [rad] [0, 1]
    dropout_prob: 0.0  # probability that a pose message is not published [0, 1]
    latency: 0.0  # delay between the measurement (stamp) and the publication of a pose [s] [0, 5]
    lost_tracking: []  # lost-tracking windows 'body:t_start:t_end' [s], added to the scenario...
    seed: 0  # seed of the noise and dropouts
    cmd_stamped: true  # cmd_vel is TwistStamped (else Twist)
    cmd_timeout: 0.5  # a command older than this counts as zero [simulated s] [0.001, 10]
    v_max: 0.7  # walker speed limit [m/s] [0, 1]
    accel_max: 1.0  # walker |acceleration| limit [m/s^2] [0.001, 20]
    omega_max: 1.2  # walker turn-rate limit [rad/s] [0.001, 1.5]
    steering_max: 1.2  # front steering angle limit [rad] [0.01, 1.2]
    bicycle_turn_limit: true  # limit the turn rate by the steering angle, |omega| <= |v|...
    wheelbase: 0.6  # walker wheelbase [m] [0.01, 5]
    goal_tolerance: 0.2  # done when the walker is this close to the goal and... [0.001, 10]
    collision_radius: 0.4  # collision when a centre distance is below this [m] [0, 10]
    duration: 0.0  # time limit [simulated s] (0: the scenario's) [0, 3600]
    wait_for_planner: true  # hold the time at 0 until a node subscribes to the robot pose and...
    wait_timeout: 30.0  # start anyway after waiting this long [wall s] [0, 3600]
    exit_on_done: false  # exit the process when the run is over
    metrics_file: ''  # write the metrics (and trajectory) as JSON here
    bag_path: ''  # record a bag here (needs friwalk_socnav.bagio)
    executor: events  # executor of the process: 'single' or 'events' (rclpy's... {single|events}
