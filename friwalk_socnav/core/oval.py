"""
Oval limit cycle and vortex field around one human (the paper, Sec. II-B; Boldrer et al. 2020).

Oval frame: a unit axis e (world frame), centre c = p_i + x_t e, axis x1 along e, x2 = e turned
+90 deg; a point maps to x = R^T (p - c), so the human sits at (x1, x2) = (-x_t, 0) and the
narrow tip points along e. The paper re-orients e = (p_r - p_i)/|p_r - p_i| every step
(`to_oval_frame`, `vortex_field`); the default controller holds an axis chosen when the robot
enters the oval (`to_frame`, `vortex_field_along`, and `encounter_axis` for the choices).

    rho(x) = 1 - (x1/b1)^2 - (x2/b2)^2 exp(nu x1)      > 0 inside, 0 on the limit cycle

All lengths in m. The field's math is compiled scalar kernels (core/jit.py) on the shape's
numbers, `OvalShape.args` = (b1, b2, nu, x_t, alpha1, alpha2, alpha2_against, boldrer); the
functions taking an OvalShape call them: a field evaluation is about half a microsecond, and
the speed plan's rollout (core/speed_plan.py) calls the same kernels.
"""
from dataclasses import dataclass, field
import math

from .jit import kernel
from .types import BodyState

F8 = 'f8'
TUPLE2 = 'UniTuple(f8, 2)'
TUPLE3 = 'UniTuple(f8, 3)'


def _sig(result, count):
    """Numba signature string: `result` of `count` float arguments."""
    return f"{result}({', '.join([F8] * count)})"


Vec2 = tuple[float, float]      # a 2D vector or point [m], or a pair of scalars


@dataclass(frozen=True)
class OvalShape:
    """Geometry and feedback gains of one oval [m, 1/m, -]."""

    b1: float
    b2: float
    nu: float
    x_t: float
    alpha1: float
    alpha2: float
    scaling: str = 'boldrer'
    # alpha2 where gamma x2 < 0; not given (None): alpha2, set by __post_init__
    alpha2_against: float = None    # type: ignore[assignment]
    # the kernels' arguments, set by __post_init__ (not compared, not printed)
    args: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.alpha2_against is None:
            object.__setattr__(self, 'alpha2_against', self.alpha2)
        object.__setattr__(self, 'args', (
            float(self.b1), float(self.b2), float(self.nu), float(self.x_t),
            float(self.alpha1), float(self.alpha2), float(self.alpha2_against),
            1.0 if self.scaling == 'boldrer' else 0.0))

    @classmethod
    def from_params(cls, p, b1=None):
        """Shape from OvalParams; `b1` overrides the size (x_t scales with it)."""
        if b1 is None:
            b1 = p.b1
        s = b1 / p.b1
        return cls(b1=b1, b2=p.epsilon * b1, nu=p.nu, x_t=p.x_t * s, alpha1=p.alpha1,
                   alpha2=p.alpha2, scaling=p.scaling)

    @property
    def x_c(self):
        """Human's position on the major axis, x_c = -x_t [m]."""
        return -self.x_t

    @property
    def reach(self):
        """
        Farthest distance [m] from the human to the limit cycle (along the axis, to the tip).

        In the per-step frame the robot is on the axis, so rho > 0 exactly when the human-robot
        distance is below x_t + b1; in any frame no point farther than this is inside.
        """
        return self.x_t + self.b1


@kernel(_sig(TUPLE2, 7))
def to_frame(px: float, py: float, human_x: float, human_y: float, ex: float, ey: float,
             x_t: float) -> Vec2:
    """Coordinates (x1, x2) [m] of point p in the oval frame with unit axis (ex, ey)."""
    dx, dy = px - human_x - x_t * ex, py - human_y - x_t * ey
    return ex * dx + ey * dy, -ey * dx + ex * dy


def line_of_sight(robot_x: float, robot_y: float, human_x: float, human_y: float) -> Vec2:
    """Return the unit human->robot vector (ex, ey); +x when the robot stands on the human."""
    ex, ey = robot_x - human_x, robot_y - human_y
    dist = math.hypot(ex, ey)
    if dist < 1e-9:
        return 1.0, 0.0
    return ex / dist, ey / dist


def encounter_axis(mode: str, robot: BodyState, human: BodyState, goal: Vec2,
                   min_speed: float = 0.05) -> Vec2:
    """
    Return the unit axis e (world frame) of an oval frame about to be held, by `mode`.

    'line_of_sight': e = (p_r - p_i)/|p_r - p_i| (the paper's axis, frozen);
    'path': e = -(p_g - p_r)/|p_g - p_r|, back along the robot's path (Boldrer's code orients
    the oval along the planned path near the obstacle);
    'relative_velocity': e = (v_i - v_r)/|v_i - v_r|, the direction from which the robot comes in
    the human's moving frame, so the oval stretches along the predicted relative track (falls
    back to the line of sight when |v_i - v_r| < min_speed [m/s]).
    robot, human: BodyState [m, m/s]; goal (x, y) [m].
    """
    if mode == 'path':
        gx, gy = goal[0] - robot.x, goal[1] - robot.y
        d = math.hypot(gx, gy)
        if d > 1e-9:
            return -gx / d, -gy / d
    elif mode == 'relative_velocity':
        rx, ry = human.vx - robot.vx, human.vy - robot.vy
        s = math.hypot(rx, ry)
        if s >= min_speed:
            return rx / s, ry / s
    return line_of_sight(robot.x, robot.y, human.x, human.y)


def to_oval_frame(px: float, py: float, robot_x: float, robot_y: float, human_x: float,
                  human_y: float, x_t: float) -> tuple[float, float, float, float]:
    """
    Coordinates (x1, x2) [m] of point p in the per-step (paper) frame of this human-robot pair.

    Also returns the frame's unit axis (cos, sin) = e = (p_r - p_i)/|p_r - p_i|. Degenerate
    (robot on the human): the axis defaults to +x.
    """
    ex, ey = line_of_sight(robot_x, robot_y, human_x, human_y)
    x1, x2 = to_frame(px, py, human_x, human_y, ex, ey, x_t)
    return x1, x2, ex, ey


@kernel(_sig(F8, 5))
def level(x1: float, x2: float, b1: float, b2: float, nu: float) -> float:
    """Oval level rho = 1 - (x1/b1)^2 - (x2/b2)^2 exp(nu x1) [-]: > 0 inside, 0 on the cycle."""
    return 1.0 - (x1 / b1) ** 2 - (x2 / b2) ** 2 * math.exp(nu * x1)


def rho(x1: float, x2: float, shape: OvalShape) -> float:
    """Oval level rho = 1 - (x1/b1)^2 - (x2/b2)^2 exp(nu x1): > 0 inside, 0 on the cycle."""
    return level(x1, x2, shape.b1, shape.b2, shape.nu)


@kernel(_sig(TUPLE2, 6))
def _nested(x1: float, x2: float, b1: float, b2: float, nu: float, x_t: float) -> Vec2:
    """nested_oval on the shape's numbers."""
    xc = -x_t
    eps = b2 / b1
    k = b1 * b1 - xc * xc
    root = math.sqrt(b1 * b1 * eps * eps * (x1 - xc) ** 2 + x2 * x2 * math.exp(nu * x1) * k)
    r = b1 * (eps * x1 * xc - eps * xc * xc + root) / (eps * k)
    return r, xc * (1.0 - r / b1)


def nested_oval(x1: float, x2: float, shape: OvalShape) -> Vec2:
    """
    Size r [m] and centre offset d [m] of the nested oval through (x1, x2).

    r = b1 [eps x1 x_c - eps x_c^2 + sqrt(b1^2 eps^2 (x1-x_c)^2 + x2^2 e^{nu x1} (b1^2-x_c^2))]
        / (eps (b1^2 - x_c^2)),    d = x_c (1 - r/b1)
    r = b1, d = 0 on the limit cycle; r -> 0, d -> x_c at the human.
    """
    return _nested(x1, x2, shape.b1, shape.b2, shape.nu, shape.x_t)


@kernel(_sig(TUPLE2, 5))
def _tangent(xb1: float, x2: float, b1: float, b2: float, nu: float) -> Vec2:
    """Feedforward on the shape's numbers."""
    ep = math.exp(0.5 * nu * xb1)
    return (-(b1 / b2) * x2 * ep,
            (b2 / b1) * xb1 / ep + (nu * b1 / (2.0 * b2)) * x2 * x2 * ep)


def feedforward(xb1: float, x2: float, shape: OvalShape) -> Vec2:
    """
    Tangent to the oval level sets at (x_bar1, x2), unit rotation sense (gamma = +1).

    f_ff = (-(b1/b2) x2 e^{nu xb1/2},
            (b2/b1) xb1 e^{-nu xb1/2} + (nu b1/(2 b2)) x2^2 e^{nu xb1/2})
    (the paper's nu/(2 b1 b2) is a typo: f_ff . grad rho = 0 needs nu b1/(2 b2)).
    """
    return _tangent(xb1, x2, shape.b1, shape.b2, shape.nu)


@kernel(_sig(TUPLE2, 8))
def _push(x1: float, x2: float, lv: float, x_t: float, alpha1: float, alpha2: float,
          alpha2_against: float, gamma: float) -> Vec2:
    """Feedback on the shape's numbers."""
    a2 = alpha2_against if gamma * x2 < 0.0 else alpha2
    return lv * alpha1 * (x1 + x_t), lv * a2 * x2


def feedback(x1: float, x2: float, level: float, shape: OvalShape,
             gamma: float = 0.0) -> Vec2:
    """
    Radial push from the human, repulsive inside: f_fb = rho (alpha1 (x1 - x_c), alpha2 x2).

    On the side of the axis against the rotation sense (gamma x2 < 0) the push away from the
    axis uses shape.alpha2_against instead: there it holds the robot where the circulation runs
    back, and with less of it the circulation carries the robot across the axis.
    """
    return _push(x1, x2, level, shape.x_t, shape.alpha1, shape.alpha2, shape.alpha2_against,
                 gamma)


@kernel(_sig(TUPLE3, 12))
def frame_field(x1: float, x2: float, gamma: float, k_rep: float, b1: float, b2: float,
                nu: float, x_t: float, alpha1: float, alpha2: float, alpha2_against: float,
                boldrer: float) -> tuple[float, float, float]:
    """field_in_frame on the shape's numbers (OvalShape.args); boldrer 1.0: that scaling."""
    lv = level(x1, x2, b1, b2, nu)
    if lv <= 0.0:
        return 0.0, 0.0, lv
    _, d = _nested(x1, x2, b1, b2, nu, x_t)
    xb1 = x1 - d
    ff1, ff2 = _tangent(xb1, x2, b1, b2, nu)
    fb1, fb2 = _push(x1, x2, lv, x_t, alpha1, alpha2, alpha2_against, gamma)
    f1, f2 = gamma * ff1 + fb1, gamma * ff2 + fb2
    if boldrer != 0.0:
        norm = math.hypot(f1, f2)
        if norm < 1e-12:
            return 0.0, 0.0, lv
        scale = k_rep * min(max(level(xb1, x2, b1, b2, nu), 0.0), 1.0) / norm
    else:
        scale = k_rep
    return scale * f1, scale * f2, lv


def field_in_frame(x1: float, x2: float, gamma: float, k_rep: float,
                   shape: OvalShape) -> tuple[float, float, float]:
    """
    Vortex field (f1, f2) in the oval frame at (x1, x2) and the level rho there.

    F = k_rep (gamma f_ff + f_fb) inside (rho > 0), 0 outside. With 'boldrer' scaling the
    magnitude is k_rep (1 - D), D = 1 - rho(x_bar1, x2): zero on the limit cycle (no heading jump
    on entry), k_rep at the human.
    """
    return frame_field(x1, x2, gamma, k_rep, *shape.args)


@kernel(_sig(TUPLE3, 16))
def world_field(px: float, py: float, human_x: float, human_y: float, ex: float, ey: float,
                gamma: float, k_rep: float, b1: float, b2: float, nu: float, x_t: float,
                alpha1: float, alpha2: float, alpha2_against: float,
                boldrer: float) -> tuple[float, float, float]:
    """vortex_field_along on the shape's numbers (OvalShape.args)."""
    x1, x2 = to_frame(px, py, human_x, human_y, ex, ey, x_t)
    f1, f2, lv = frame_field(x1, x2, gamma, k_rep, b1, b2, nu, x_t, alpha1, alpha2,
                             alpha2_against, boldrer)
    return ex * f1 - ey * f2, ey * f1 + ex * f2, lv


def vortex_field_along(px: float, py: float, human_x: float, human_y: float, ex: float,
                       ey: float, gamma: float, k_rep: float,
                       shape: OvalShape) -> tuple[float, float, float]:
    """
    Vortex field (Fx, Fy) in the world frame at point p for the oval with unit axis (ex, ey).

    The field is computed in the oval frame and rotated back to the world with R = [e, e_perp]
    (which the authors' code forgot); also returns rho at p. gamma = -1 makes the robot circle
    the human clockwise seen from above, i.e. move to its own left when approaching (z >= 0).
    """
    return world_field(px, py, human_x, human_y, ex, ey, gamma, k_rep, *shape.args)


@kernel(_sig(TUPLE2, 3))
def bounded(fx: float, fy: float, limit: float) -> Vec2:
    """Scale (fx, fy) down to norm `limit` when it is longer (limit <= 0: unchanged)."""
    if limit <= 0.0:
        return fx, fy
    norm = math.hypot(fx, fy)
    if norm <= limit:
        return fx, fy
    return fx * limit / norm, fy * limit / norm


def vortex_field(px: float, py: float, robot_x: float, robot_y: float, human_x: float,
                 human_y: float, gamma: float, k_rep: float,
                 shape: OvalShape) -> tuple[float, float, float]:
    """Vortex field (Fx, Fy) and rho at p with the paper's per-step human->robot axis."""
    ex, ey = line_of_sight(robot_x, robot_y, human_x, human_y)
    return vortex_field_along(px, py, human_x, human_y, ex, ey, gamma, k_rep, shape)


def robot_level(robot_x: float, robot_y: float, human_x: float, human_y: float,
                shape: OvalShape) -> float:
    """Return rho of the robot in the per-step oval (robot on its axis: x1 = chi - x_t, x2 = 0)."""
    chi = math.hypot(robot_x - human_x, robot_y - human_y)
    return 1.0 - ((chi - shape.x_t) / shape.b1) ** 2


def boundary(human_x: float, human_y: float, axis_yaw: float, shape: OvalShape,
             samples: int = 120) -> tuple[list[float], list[float]]:
    """
    Points (xs, ys) [m] of the limit cycle in the world, for plots and markers.

    Solves rho = 0 for x2 at each x1 in [-b1, b1]; axis_yaw is the direction of e [rad].
    """
    c, s = math.cos(axis_yaw), math.sin(axis_yaw)
    cx, cy = human_x + shape.x_t * c, human_y + shape.x_t * s
    top, bottom = [], []
    for k in range(samples + 1):
        x1 = -shape.b1 + 2.0 * shape.b1 * k / samples
        x2 = shape.b2 * math.sqrt(max(1.0 - (x1 / shape.b1) ** 2, 0.0)
                                  * math.exp(-shape.nu * x1))
        top.append((x1, x2))
        bottom.append((x1, -x2))
    pts = top + bottom[::-1]
    return ([cx + c * a - s * b for a, b in pts], [cy + s * a + c * b for a, b in pts])
