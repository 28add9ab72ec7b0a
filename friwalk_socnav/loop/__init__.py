"""
The planner loop: every safety rule of the planner, in plain Python, for every shell.

`PlannerLoop` (planner_loop.py) takes timestamped pose events, goal events and clock ticks
and returns a `Tick` (the command and why); the planner node and replay (open and closed loop)
drive it. `NodeParams` and the physical caps are in params.py.
"""
