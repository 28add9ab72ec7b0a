"""
Thin rclpy shell around the core: the `planner` and `simulator` nodes.

Nothing outside this package imports rclpy; the nodes only convert messages to core types,
hold parameters, timers and QoS, and publish what the core computes.
"""
