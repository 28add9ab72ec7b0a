"""Oval limit cycle, nested ovals and vortex field (the paper, Sec. II-B)."""
from dataclasses import replace
import math

from friwalk_socnav.core.oval import (
    boundary, feedback, feedforward, field_in_frame, nested_oval, OvalShape, rho, robot_level,
    to_oval_frame, vortex_field)
from friwalk_socnav.core.params import Params
import pytest

# the paper's published oval (the default oval is larger, see the README)
SHAPE = OvalShape.from_params(Params().with_values({'preset': 'paper'}).oval)


def on_cycle(x1, shape=SHAPE, sign=1.0):
    """Return a point of the limit cycle rho = 0 at abscissa x1."""
    x2 = shape.b2 * math.sqrt((1 - (x1 / shape.b1) ** 2) * math.exp(-shape.nu * x1))
    return x1, sign * x2


def grad_rho(x1, x2, s=SHAPE):
    e = math.exp(s.nu * x1)
    return (-2 * x1 / s.b1 ** 2 - s.nu * (x2 / s.b2) ** 2 * e, -2 * x2 / s.b2 ** 2 * e)


def test_paper_shape():
    assert (SHAPE.b1, SHAPE.b2, SHAPE.nu) == (2.5, 1.25, 0.5)
    assert 0.0 <= SHAPE.x_t < SHAPE.b1


def test_rho_inside_on_outside():
    assert rho(0.0, 0.0, SHAPE) == 1.0
    assert rho(-SHAPE.x_t, 0.0, SHAPE) > 0.0           # the human is inside
    for x1 in (-2.0, -0.5, 0.0, 1.0, 2.4):
        a, b = on_cycle(x1)
        assert rho(a, b, SHAPE) == pytest.approx(0.0, abs=1e-12)
        assert rho(a, 1.1 * b, SHAPE) < 0.0
        assert rho(a, 0.9 * b, SHAPE) > 0.0
    assert rho(3.0, 0.0, SHAPE) < 0.0


def test_wide_end_at_the_human():
    # nu > 0: the oval is wider behind the centre (human side, x1 < 0) than toward the robot
    assert on_cycle(-1.0)[1] > on_cycle(1.0)[1]


@pytest.mark.parametrize('x1', [-2.4, -1.5, -0.3, 0.0, 0.7, 1.9, 2.4])
@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_feedforward_tangent_on_limit_cycle(x1, sign):
    a, b = on_cycle(x1, sign=sign)
    f = feedforward(a, b, SHAPE)     # on the limit cycle x_bar1 = x1
    g = grad_rho(a, b)
    assert abs(f[0] * g[0] + f[1] * g[1]) < 1e-9 * math.hypot(*f) * math.hypot(*g)
    assert math.hypot(*f) > 1e-3


def test_nested_ovals_at_their_limits():
    for x1 in (-2.0, 0.0, 1.5):
        r, d = nested_oval(*on_cycle(x1), SHAPE)
        assert r == pytest.approx(SHAPE.b1) and d == pytest.approx(0.0, abs=1e-12)
    r, d = nested_oval(-SHAPE.x_t, 0.0, SHAPE)
    assert r == pytest.approx(0.0, abs=1e-12) and d == pytest.approx(-SHAPE.x_t)
    # sizes grow monotonically from the human outward along the axis
    sizes = [nested_oval(SHAPE.x_c + d, 0.0, SHAPE)[0] for d in (0.2, 0.8, 1.5, 2.5, 3.5)]
    assert sizes == sorted(sizes)


def test_field_zero_outside_and_fades_at_boundary():
    fx, fy, level = field_in_frame(3.0, 0.0, 1, 2.0, SHAPE)
    assert (fx, fy) == (0.0, 0.0) and level < 0
    near = field_in_frame(SHAPE.b1 - 1e-4, 0.0, 1, 2.0, SHAPE)
    assert math.hypot(near[0], near[1]) < 1e-3          # no jump on entering the oval
    deep = field_in_frame(0.0, 0.0, 1, 2.0, SHAPE)
    assert 0.1 < math.hypot(deep[0], deep[1]) <= 2.0    # bounded by k_rep


def test_field_robot_west_of_human_gamma_minus_one_pushes_north():
    # robot west of the human, gamma = -1 -> pushed north (its left when facing east)
    fx, fy, level = vortex_field(-2.0, 0.0, -2.0, 0.0, 0.0, 0.0, -1, 1.0, SHAPE)
    assert level > 0 and fy > 0
    fx, fy, _ = vortex_field(-2.0, 0.0, -2.0, 0.0, 0.0, 0.0, 1, 1.0, SHAPE)
    assert fy < 0


@pytest.mark.parametrize('angle', [0.3, 1.7, -2.5, math.pi])
def test_field_rotates_with_the_scene(angle):
    c, s = math.cos(angle), math.sin(angle)

    def rot(x, y):
        return c * x - s * y, s * x + c * y
    robot, human, point = (-2.0, 0.4), (0.3, -0.2), (-1.5, 0.9)
    f = vortex_field(*point, *robot, *human, -1, 1.5, SHAPE)
    g = vortex_field(*rot(*point), *rot(*robot), *rot(*human), -1, 1.5, SHAPE)
    assert g[0] == pytest.approx(rot(f[0], f[1])[0], abs=1e-12)
    assert g[1] == pytest.approx(rot(f[0], f[1])[1], abs=1e-12)
    assert g[2] == pytest.approx(f[2])


def test_frame_maps_human_to_minus_xt():
    x1, x2, ex, ey = to_oval_frame(1.0, 2.0, 4.0, 6.0, 1.0, 2.0, SHAPE.x_t)
    assert (x1, x2) == (pytest.approx(-SHAPE.x_t), pytest.approx(0.0, abs=1e-12))
    assert (ex, ey) == (pytest.approx(0.6), pytest.approx(0.8))


def test_robot_level_matches_rho_and_reach():
    assert robot_level(-3.0, 0.0, 0.0, 0.0, SHAPE) == pytest.approx(
        rho(*to_oval_frame(-3.0, 0.0, -3.0, 0.0, 0.0, 0.0, SHAPE.x_t)[:2], SHAPE))
    assert robot_level(SHAPE.reach - 1e-6, 0.0, 0.0, 0.0, SHAPE) > 0.0
    assert robot_level(SHAPE.reach + 1e-6, 0.0, 0.0, 0.0, SHAPE) < 0.0


def test_boundary_points_lie_on_limit_cycle():
    xs, ys = boundary(1.0, -1.0, 0.7, SHAPE, samples=40)
    c, s = math.cos(0.7), math.sin(0.7)
    for x, y in zip(xs, ys):
        dx, dy = x - 1.0 - SHAPE.x_t * c, y + 1.0 - SHAPE.x_t * s
        assert rho(c * dx + s * dy, -s * dx + c * dy, SHAPE) == pytest.approx(0.0, abs=1e-9)


def test_feedback_against_the_sense_uses_its_own_gain():
    # the push away from the axis, alpha2 x2, is alpha2_against on the side the rotation
    # sense does not pass on (gamma x2 < 0), alpha2 elsewhere; the plain shape has them equal
    assert SHAPE.alpha2_against == SHAPE.alpha2
    weak = replace(SHAPE, alpha2_against=0.25 * SHAPE.alpha2)
    level = 0.4
    for gamma, x2, alpha2 in ((1, 0.3, SHAPE.alpha2), (-1, -0.3, SHAPE.alpha2),
                              (-1, 0.3, weak.alpha2_against), (1, -0.3, weak.alpha2_against)):
        fb1, fb2 = feedback(0.5, x2, level, weak, gamma)
        assert fb2 == pytest.approx(level * alpha2 * x2)
        assert fb1 == feedback(0.5, x2, level, SHAPE, gamma)[0]
        assert feedback(0.5, x2, level, SHAPE, gamma) == feedback(0.5, x2, level, SHAPE)


def test_weaker_feedback_against_the_sense_turns_the_field_toward_the_axis():
    # beside the tip on the side against gamma = +1 (x2 < 0), the full feedback pushes out to
    # the limit cycle on that side; with less of it the circulation (toward +x2) takes over
    x1, x2 = 1.0, -0.4
    full = field_in_frame(x1, x2, 1, 2.0, SHAPE)
    weak = field_in_frame(x1, x2, 1, 2.0, replace(SHAPE, alpha2_against=0.0))
    assert full[1] < 0.0 < weak[1]
    assert math.hypot(*full[:2]) == pytest.approx(math.hypot(*weak[:2]))   # same magnitude
    # on the sense's own side nothing changes
    assert (field_in_frame(x1, -x2, 1, 2.0, SHAPE)
            == field_in_frame(x1, -x2, 1, 2.0, replace(SHAPE, alpha2_against=0.0)))
