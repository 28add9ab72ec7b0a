"""
Plain data types passed between the core and the shells (nodes, replay, simulation).

Units are SI (m, s, rad). Positions and headings are in the world (mocap) frame,
ENU with z up and yaw counter-clockwise from +x (REP-103). Named tuples: immutable, and cheap
to build in the control loop (a frozen dataclass costs several times more per instance).
"""
import math
from typing import NamedTuple


class BodyState(NamedTuple):
    """
    Planar pose and velocity of a tracked body (robot or human).

    x, y: position in the world frame [m]; yaw: heading [rad], counter-clockwise from +x;
    vx, vy: world-frame velocity [m/s]; stamp: time of the measurement [s].
    """

    x: float
    y: float
    yaw: float
    vx: float = 0.0
    vy: float = 0.0
    stamp: float = 0.0

    @property
    def speed(self) -> float:
        """Magnitude of the planar velocity [m/s]."""
        return math.hypot(self.vx, self.vy)


class Command(NamedTuple):
    """
    Motion command for the FriWalk.

    v: forward speed [m/s]; omega: turn rate [rad/s], positive counter-clockwise;
    steering: front steering angle [rad], positive to the left (bicycle model).
    """

    v: float = 0.0
    omega: float = 0.0
    steering: float = 0.0


class Internals(NamedTuple):
    """
    What the controller decided in one step, for debugging, plotting and bags.

    z: opinion (> 0: robot passes moving to its left, human on its right);
    u: attention [-]; gamma: rotation sense of the attended vortex (+1/-1, 0 when none);
    attended: index of the attended human in the input list, -1 when none;
    rho: oval level rho_i of the robot for each human (> 0 inside the limit cycle);
    k_rep: repulsion gain used [-]; heading_desired: atan2 of the total field [rad];
    at_goal: robot within the goal tolerance;
    axes: per human, the direction [rad] of the oval's axis e (world frame) used this step, NaN
    where the human has no oval frame (held frames exist only during an encounter);
    guarded: the clearance guard replaced the field's command this step (core/guard.py);
    reason: which stage decided the command and how, e.g. 'field' (the vortex field's command
    as it is), 'filter:slow' (the safety stage lowered the speed); the loop adds its own
    (stale, stop zone, ...); cause: what that stage acted on (core/reasons.py: the human
    whose vortex shapes the pass and its sense, the humans let through and the speed cap
    [m/s], or the clearance [m] the safety stage's command keeps), () for the field alone.
    """

    z: float = 0.0
    u: float = 0.0
    gamma: int = 0
    attended: int = -1
    rho: tuple = ()
    k_rep: float = 0.0
    heading_desired: float = 0.0
    at_goal: bool = False
    axes: tuple = ()
    guarded: bool = False
    reason: str = 'field'
    cause: tuple = ()


def walked(state: BodyState, t: float) -> BodyState:
    """Return the body t [s] after `state` at constant velocity, stamped stamp + t (p + v t)."""
    return BodyState(state.x + state.vx * t, state.y + state.vy * t, state.yaw, state.vx,
                     state.vy, state.stamp + t)
