"""Opinion and attention dynamics (the paper, Sec. II-A): pitchfork, signs, attention, bounds."""
import math

from friwalk_socnav.core.opinion import (
    approach, attention_step, attention_target, attention_target_ttc, opinion_rate,
    opinion_step, OpinionState, perceived_opinion, relative_heading, wrap)
from friwalk_socnav.core.params import OpinionParams
from friwalk_socnav.core.types import BodyState
import pytest


def settle(z0, u, p, z_hat=0.0, dt=0.01, seconds=20.0):
    z = z0
    for _ in range(int(seconds / dt)):
        z = opinion_step(z, u, z_hat, dt, p)
    return z


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_pitchfork_above_critical_attention_opinion_leaves_zero(sign):
    p = OpinionParams()
    u = 2.0 * p.u_critical
    z = settle(sign * 1e-6, u, p)
    assert sign * z > 0.5 * u / p.d_r   # a committed opinion of the perturbation's sign


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_pitchfork_below_critical_attention_opinion_returns_to_zero(sign):
    p = OpinionParams()
    z = settle(sign * 0.05, 0.5 * p.u_critical, p)
    assert abs(z) < 1e-4


@pytest.mark.parametrize('u, z_hat', [(0.0, 0.0), (1.2, 1e9), (0.7, -1e9)])
def test_opinion_step_is_exact_while_the_drive_is_held(u, z_hat):
    # with the tanh saturated at +-1 (or no attention) the drive is constant over the step and
    # dz/dt = -d_r z + drive has the closed form z0 e^(-d_r t) + drive / d_r (1 - e^(-d_r t))
    p = OpinionParams(d_r=1.5)
    z0, dt = -0.3, 0.37
    drive = u * math.copysign(1.0, z_hat) if u else 0.0
    decay = math.exp(-p.d_r * dt)
    assert opinion_step(z0, u, z_hat, dt, p) == pytest.approx(
        z0 * decay + drive / p.d_r * (1.0 - decay), rel=1e-12)


@pytest.mark.parametrize('z, u, z_hat', [(0.2, 1.0, -0.001), (-0.4, 0.3, 0.002), (0.0, 1.5, 0.0)])
def test_opinion_step_follows_the_paper_s_rate_for_a_short_step(z, u, z_hat):
    # (z(dt) - z) / dt -> dz/dt of the paper's equation as dt -> 0
    p = OpinionParams(b_r=0.01)
    dt = 1e-7
    assert (opinion_step(z, u, z_hat, dt, p) - z) / dt == pytest.approx(
        opinion_rate(z, u, z_hat, p), rel=1e-5, abs=1e-6)


@pytest.mark.parametrize('bias', [0.5, -0.5])
def test_a_positive_bias_commits_the_opinion_to_passing_left(bias):
    # b_r > 0 favours z > 0 (the robot moves to its left) with no cue and no prior opinion
    p = OpinionParams(b_r=bias)
    z = settle(0.0, 2.0 * p.u_critical, p)
    assert math.copysign(1.0, z) == math.copysign(1.0, bias) and abs(z) > 1e-3


def test_critical_attention_is_d_over_alpha():
    p = OpinionParams(d_r=1.5, alpha_r=100.0)
    assert p.u_critical == pytest.approx(0.015)


def test_relative_heading_zero_when_walking_straight_at_robot():
    # human at (3, 0) facing west toward the robot at the origin
    assert relative_heading(0.0, 0.0, 3.0, 0.0, math.pi) == pytest.approx(0.0, abs=1e-12)


def test_cue_positive_when_human_drifts_to_robots_right():
    # robot at origin facing +x (its right is -y); human at (3, 0) heading a bit toward -y
    eta = relative_heading(0.0, 0.0, 3.0, 0.0, math.pi + 0.2)
    assert eta > 0.0
    p = OpinionParams()
    assert perceived_opinion(eta, p) == pytest.approx(math.tan(0.2))
    assert settle(0.0, 1.0, p, z_hat=perceived_opinion(eta, p), seconds=3.0) > 0.3


def test_cue_is_clipped_and_sin_option():
    p = OpinionParams()
    assert perceived_opinion(math.pi / 2 - 1e-9, p) == p.z_hat_max
    assert perceived_opinion(-math.pi / 2, p) == -p.z_hat_max
    assert perceived_opinion(0.3, OpinionParams(cue='sin')) == pytest.approx(math.sin(0.3))


def test_attention_half_way_at_critical_distance():
    p = OpinionParams()
    g_half = p.u_min + 0.5 * (p.u_max - p.u_min)
    assert attention_target(1.0, p.R_r, p) == pytest.approx(g_half)
    assert attention_target(0.5, 0.5 * p.R_r, p) == pytest.approx(g_half)
    assert attention_target(1.0, 0.5, p) > 0.99 * p.u_max
    assert attention_target(0.0, 1.0, p) == p.u_min       # walking away: resting attention
    assert approach(math.pi) == 0.0 and approach(0.0) == 1.0


@pytest.mark.parametrize('n', [1.0, 3.0, 7.0])
def test_attention_steepness_is_the_hill_exponent(n):
    # at twice / half the critical distance the share of the span is 1 / (1 + 2^n) / 2^n / (...)
    p = OpinionParams(n=n, u_min=0.1, u_max=1.5)
    span = p.u_max - p.u_min
    assert attention_target(1.0, 2.0 * p.R_r, p) == pytest.approx(p.u_min + span / (1 + 2 ** n))
    assert attention_target(1.0, 0.5 * p.R_r, p) == pytest.approx(
        p.u_min + span * 2 ** n / (1 + 2 ** n))


def test_ttc_attention():
    p = OpinionParams(attention_mode='ttc')
    assert attention_target_ttc(-1.0, 2.0, p) == p.u_min   # not closing
    half = p.u_min + 0.5 * (p.u_max - p.u_min)
    assert attention_target_ttc(1.0, p.R_r, p) == pytest.approx(half)   # TTC = R_r
    # a contact twice as far off in time: (R_r / TTC)^n / ((R_r / TTC)^n + 1) with R_r / TTC = 1/2
    assert attention_target_ttc(0.5, p.R_r, p) == pytest.approx(
        p.u_min + (p.u_max - p.u_min) / (1 + 2 ** p.n))


def test_attention_step_first_order_lag():
    p = OpinionParams(tau_u=1.0)
    assert attention_step(0.0, 1.0, 1.0, p) == pytest.approx(1.0 - math.exp(-1.0))
    assert attention_step(0.3, 1.0, 1e6, p) == pytest.approx(1.0)


@pytest.mark.parametrize('dt', [1e-3, 0.02, 1.0, 1e3])
def test_state_stays_bounded_for_any_step_and_input(dt):
    p = OpinionParams()
    z = 0.9
    for k in range(200):
        z = opinion_step(z, p.u_max, 1e9 * (-1) ** k, dt, p)
        assert math.isfinite(z)
        assert abs(z) <= max(0.9, p.u_max / p.d_r) + 1e-12


def test_state_update_and_reset():
    p = OpinionParams(z_initial=-0.01)
    s = OpinionState(p)
    assert (s.z, s.u) == (-0.01, p.u_min)
    robot = BodyState(0.0, 0.0, 0.0)
    human = BodyState(2.0, 0.0, math.pi + 0.3)
    for _ in range(100):
        s.update(robot, human, 0.02)
    assert s.u > 1.0 and s.z > 0.0
    copy = s.copy()
    s.reset()
    assert (s.z, s.u) == (-0.01, p.u_min) and copy.z > 0.0


def test_wrap_range():
    for a in (-10.0, -math.pi, 0.0, math.pi, 3 * math.pi, 7.0):
        w = wrap(a)
        assert -math.pi < w <= math.pi
        assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-12)
        assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-12)
