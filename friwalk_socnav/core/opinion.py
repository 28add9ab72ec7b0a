"""
Attention and opinion dynamics of the robot about one attended human (the paper, Sec. II-A).

Cathcart, Santos, Park, Leonard (IROS 2023), after Bizyaeva et al. (TAC 2022):

    tau_u du/dt = -u + g(kappa, chi)
    dz/dt       = -d_r z + u tanh(alpha_r z + gamma_r z_hat + b_r)

z > 0: the robot passes by moving to its left (the human on its right). Angles in rad,
distances in m, time in s. Plain floats and the math module: one call is a few hundred ns.
"""
import math

import numpy as np

from .jit import kernel
from .params import OpinionParams
from .types import BodyState

TWO_PI = 2.0 * math.pi


@kernel('f8(f8)')
def wrap(angle: float) -> float:
    """
    Map an angle [rad] to (-pi, pi]: the IEEE remainder of angle / 2 pi, exact.

    fmod is exact, and so is the one subtraction of 2 pi from a remainder in (pi, 2 pi)
    (Sterbenz): the result is math.remainder's (compiled, core/jit.py, where math.remainder is
    not available). NaN and +-inf give NaN.
    """
    a = np.fmod(angle, TWO_PI)
    if a > math.pi:
        a -= TWO_PI
    elif a < -math.pi:
        a += TWO_PI
    return math.pi if a == -math.pi else a


def relative_heading(robot_x: float, robot_y: float, human_x: float, human_y: float,
                     human_yaw: float) -> float:
    """
    Human's heading relative to the line from the human to the robot [rad].

    eta = wrap(theta_i - atan2(p_r - p_i)): 0 when the human walks straight at the robot,
    > 0 when the heading is turned counter-clockwise from that line (the human drifts toward
    the robot's right).
    """
    return wrap(human_yaw - math.atan2(robot_y - human_y, robot_x - human_x))


def perceived_opinion(eta: float, p: OpinionParams) -> float:
    """Return the perceived human opinion z_hat = tan(eta) (or sin eta), clipped to +-z_hat_max."""
    if p.cue == 'sin':
        z_hat = math.sin(eta)
    else:
        c = math.cos(eta)
        z_hat = math.copysign(p.z_hat_max, math.sin(eta)) if abs(c) < 1e-12 else math.tan(eta)
    return max(-p.z_hat_max, min(p.z_hat_max, z_hat))


def approach(eta: float) -> float:
    """Return kappa = max(cos eta, 0): 1 walking straight at the robot, 0 walking away/across."""
    return max(math.cos(eta), 0.0)


def hill(x: float, half: float, n: float) -> float:
    """x^n / (x^n + half^n) for x, half >= 0 (0 when both are 0)."""
    if x <= 0.0:
        return 0.0
    r = half / x
    return 1.0 / (1.0 + r ** n)


def attention_target(kappa: float, chi: float, p: OpinionParams) -> float:
    """
    Distance-driven attention g = u_min + (u_max - u_min) (R_r kappa)^n / ((R_r kappa)^n + chi^n).

    Half-way at chi = R_r kappa [m]; u_min for a human walking away (kappa = 0).
    """
    return p.u_min + (p.u_max - p.u_min) * hill(p.R_r * kappa, chi, p.n)


def attention_target_ttc(closing_speed: float, chi: float, p: OpinionParams) -> float:
    """
    TTC-driven attention g = u_min + (u_max - u_min) (R_r/TTC)^n / ((R_r/TTC)^n + 1).

    TTC = chi / closing_speed [s] along the line of sight; u_min when not closing.
    R_r is then read as a time scale [s] (half-way at TTC = R_r).
    """
    if closing_speed <= 0.0:
        return p.u_min
    ttc = chi / closing_speed
    return p.u_min + (p.u_max - p.u_min) * hill(p.R_r, ttc, p.n)


def attention_step(u: float, g: float, dt: float, p: OpinionParams) -> float:
    """One exact step of tau_u du/dt = -u + g with g held over dt [s] (stable for any dt)."""
    a = math.exp(-dt / p.tau_u)
    return g + (u - g) * a


def opinion_rate(z: float, u: float, z_hat: float, p: OpinionParams,
                 social: float = 0.0) -> float:
    """
    dz/dt = -d_r z + u tanh(alpha_r z + gamma_r z_hat + b_r + social) [1/s].

    `social` adds gamma_c z_k in the two-agent mode (the paper's Fig. 5).
    """
    return -p.d_r * z + u * math.tanh(p.alpha_r * z + p.gamma_r * z_hat + p.b_r + social)


def opinion_step(z: float, u: float, z_hat: float, dt: float, p: OpinionParams,
                 social: float = 0.0) -> float:
    """
    One exponential-Euler step of the opinion over dt [s].

    The linear decay -d_r z is integrated exactly and the bounded drive u tanh(.) held over the
    step, so |z| never exceeds max(|z|, u/d_r): finite for any finite input and any dt.
    """
    a = math.exp(-p.d_r * dt)
    drive = u * math.tanh(p.alpha_r * z + p.gamma_r * z_hat + p.b_r + social)
    return z * a + (1.0 - a) / p.d_r * drive


def closing_speed(robot: BodyState, human: BodyState) -> float:
    """Speed [m/s] at which robot and human approach along their line of sight (> 0: closing)."""
    dx, dy = robot.x - human.x, robot.y - human.y
    chi = math.hypot(dx, dy)
    if chi < 1e-9:
        return 0.0
    return -(dx * (robot.vx - human.vx) + dy * (robot.vy - human.vy)) / chi


class OpinionState:
    """
    Attention u and opinion z about the attended human, with reset to neutral.

    `update` is the per-step rule of Sec. II-A and step 2 of Algorithm 1: attention first, then
    opinion with the new attention.
    """

    __slots__ = ('p', 'z', 'u')

    def __init__(self, p):
        self.p = p
        self.reset()

    def reset(self):
        """Neutral opinion and resting attention: z = z_initial, u = u_min."""
        self.z = self.p.z_initial
        self.u = self.p.u_min

    def copy(self):
        other = OpinionState(self.p)
        other.z, other.u = self.z, self.u
        return other

    def update(self, robot, human, dt, social=0.0):
        """Advance u and z by dt [s] about `human` (BodyState); returns (z, u)."""
        p = self.p
        eta = relative_heading(robot.x, robot.y, human.x, human.y, human.yaw)
        chi = math.hypot(human.x - robot.x, human.y - robot.y)
        if p.attention_mode == 'ttc':
            g = attention_target_ttc(closing_speed(robot, human), chi, p)
        else:
            g = attention_target(approach(eta), chi, p)
        self.u = attention_step(self.u, g, dt, p)
        self.z = opinion_step(self.z, self.u, perceived_opinion(eta, p), dt, p, social)
        return self.z, self.u
