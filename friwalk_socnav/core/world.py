"""
One step of the simulated world: the humans' models, then the FriWalk's kinematics.

The batch simulation (simulation.py), the simulator node and closed-loop replay all advance
their world with `step_world`, so a walker and its humans move the same way in each.
"""
from typing import Optional, Sequence

from .kinematics import FRIWALK_LIMITS, KinematicLimits, unicycle_step
from .types import BodyState, Command


def step_humans(models: Sequence, states: Sequence[BodyState], robot: BodyState, t: float,
                dt: float) -> list[BodyState]:
    """
    Advance every human model by dt [s] from `states` at time t [s]; returns the new states.

    A model with `sees_others` also gets the states of the other humans present at t
    (`others=`; a replayed human outside its recording is absent).
    """
    out = []
    for i, (model, state) in enumerate(zip(models, states)):
        if getattr(model, 'sees_others', False):
            others = [s for j, (m, s) in enumerate(zip(models, states))
                      if j != i and getattr(m, 'present', lambda _t: True)(t)]
            out.append(model.step(state, robot, t, dt, others=others))
        else:
            out.append(model.step(state, robot, t, dt))
    return out


def step_world(robot: BodyState, command: Command, models: Sequence,
               humans: Sequence[BodyState], t: float, dt: float,
               limits: KinematicLimits = FRIWALK_LIMITS,
               v_robot: Optional[float] = None) -> tuple[BodyState, list[BodyState]]:
    """
    Advance the world by dt [s] from time t [s]; returns (robot, humans).

    robot: BodyState of the walker; command: its Command (v [m/s], omega [rad/s]); models: the
    human models (core.humans, `.step(state, robot, t, dt)`, see step_humans), one per state
    in `humans` (both may be empty: humans replayed from a bag are not stepped here); limits:
    the walker's KinematicLimits (default: kinematics.FRIWALK_LIMITS, the front-steered
    walker); v_robot: its current speed [m/s] (default: the state's). The humans see the robot
    where it was at t.
    """
    humans = step_humans(models, humans, robot, t, dt)
    robot = unicycle_step(robot, command.v, command.omega, dt, limits, v_robot)
    return robot, humans
