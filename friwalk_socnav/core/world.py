"""
One step of the simulated world: the humans' models, then the FriWalk's kinematics.

The batch simulation (simulation.py), the simulator node and closed-loop replay all advance
their world with `step_world`, so a walker and its humans move the same way in each.
"""
from .kinematics import KinematicLimits, unicycle_step


def step_world(robot, command, models, humans, t, dt, limits=KinematicLimits(), v_robot=None):
    """
    Advance the world by dt [s] from time t [s]; returns (robot, humans).

    robot: BodyState of the walker; command: its Command (v [m/s], omega [rad/s]); models: the
    human models (core.humans, `.step(state, robot, t, dt)`), one per state in `humans` (both
    may be empty: humans replayed from a bag are not stepped here); limits: the walker's
    KinematicLimits; v_robot: its current speed [m/s] (default: the state's). The humans see
    the robot where it was at t.
    """
    humans = [m.step(h, robot, t, dt) for m, h in zip(models, humans)]
    robot = unicycle_step(robot, command.v, command.omega, dt, limits, v_robot)
    return robot, humans
