planner:
  ros__parameters: {}
