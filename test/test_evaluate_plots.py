"""Tests of friwalk_socnav.plots: the paper-style figures from arrays and from core runs."""

import math

from friwalk_socnav import plots
from friwalk_socnav.core.oval import OvalShape
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import paper_scenarios
from friwalk_socnav.core.simulation import simulate
import matplotlib.pyplot as plt
import numpy as np
import pytest

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def straight_run(steps=50, humans=2):
    t = np.arange(steps) * 0.1
    robot = np.stack([np.linspace(-2, 2, steps), np.zeros(steps)], axis=1)
    hum = np.full((steps, humans, 2), np.nan)
    for i in range(humans):
        hum[10:, i, 0] = np.linspace(3, -3, steps - 10)
        hum[10:, i, 1] = 0.5 * (i + 1)
    inside = np.zeros(steps, dtype=bool)
    inside[20:30] = True
    return t, robot, hum, inside, np.sin(t), np.abs(np.cos(t))


def test_plot_trajectories_from_arrays(tmp_path):
    t, robot, hum, inside, z, u = straight_run()
    oval = plots.oval_at(robot[25], hum[25, 0], Params().oval)
    path = plots.plot_trajectories(t, robot, hum, inside, z, u, (2.0, 0.0),
                                   tmp_path / 'fig.png', 'arrays', oval=oval, moment=25,
                                   human_goals=[(-3.0, 0.5), None])
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 5000


def test_the_trajectory_panel_explains_every_line_it_draws():
    t, robot, hum, inside, _, _ = straight_run()
    oval = plots.oval_at(robot[25], hum[25, 0], Params().oval)
    fig, ax = plt.subplots()
    plots._draw_xy(ax, robot, hum, inside, (2.0, 0.0), None, oval, 25, t=t,
                   names=['alice', 'bob'])
    labels = [line.get_label() for line in ax.get_lines() if not line.get_label().startswith('_')]
    k, i, d = plots.closest_approach(robot, hum)
    assert labels[:2] == ['alice', 'bob']          # one colour and name per person
    assert 'walker' in labels and 'walker (inside a limit cycle)' in labels
    assert 'start' in labels and f'every {plots.TIME_MARK:g} s' in labels
    assert f'closest approach {d:.2f} m at {t[k]:.1f} s' in labels
    assert f'limit cycle at {t[25]:.1f} s' in labels
    colours = {line.get_label(): line.get_color() for line in ax.get_lines()}
    assert colours['alice'] != colours['bob'] != plots.ROBOT
    plt.close(fig)


def test_closest_approach_is_the_smallest_distance_over_time_and_humans():
    t, robot, hum, inside, _, _ = straight_run()
    k, i, d = plots.closest_approach(robot, hum)
    dist = np.hypot(hum[..., 0] - robot[:, None, 0], hum[..., 1] - robot[:, None, 1])
    assert d == pytest.approx(np.nanmin(dist)) and dist[k, i] == pytest.approx(d) and i == 0
    assert plots.closest_approach(robot, np.full_like(hum, np.nan)) is None
    assert plots.closest_approach(robot, np.zeros((len(robot), 0, 2))) is None


@pytest.mark.parametrize('humans', [0, 1])
def test_plot_trajectories_without_humans_or_internals(tmp_path, humans):
    t, robot, hum, inside, _, _ = straight_run(humans=humans)
    if humans:
        hum[:] = np.nan   # a human never present
    plots.plot_trajectories(t, robot, hum, None, None, None, None, tmp_path / 'f.png')
    assert (tmp_path / 'f.png').read_bytes()[:8] == PNG_MAGIC


def test_robot_line_is_dashed_exactly_inside_the_limit_cycle():
    t, robot, hum, inside, _, _ = straight_run()
    fig, ax = plt.subplots()
    try:
        plots._draw_robot_path(ax, robot, inside)
        dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == '--']
        solid = [ln for ln in ax.get_lines()
                 if ln.get_linestyle() == '-' and len(ln.get_xdata()) > 1]
    finally:
        plt.close(fig)
    assert len(dashed) == 1 and len(solid) == 2
    xs = dashed[0].get_xdata()
    # dashed from the first inside sample up to the first sample outside again
    assert math.isclose(xs[0], robot[20, 0]) and math.isclose(xs[-1], robot[30, 0])
    covered = np.concatenate([ln.get_xdata() for ln in solid + dashed])
    assert set(np.round(robot[:, 0], 9)) <= set(np.round(covered, 9))


def test_representative_moment_is_the_closest_approach_inside():
    t, robot, hum, inside, _, _ = straight_run()
    k, i = plots.representative_moment(robot, hum, inside)
    assert inside[k] and i == 0
    d = np.hypot(hum[..., 0] - robot[:, None, 0], hum[..., 1] - robot[:, None, 1])
    inside_d = np.where(inside[:, None], d, np.inf)
    assert d[k, i] == np.nanmin(inside_d)
    assert plots.representative_moment(robot, np.zeros((len(robot), 0, 2)), inside) == \
        (None, None)


def test_oval_points_face_the_robot():
    params = Params().oval
    shape = OvalShape.from_params(params)
    human, robot = (1.0, -1.0), (4.0, 3.0)
    xs, ys = plots.oval_at(robot, human, params)
    e = np.array(robot) - np.array(human)
    e /= np.linalg.norm(e)
    along = (np.array(xs) - human[0]) * e[0] + (np.array(ys) - human[1]) * e[1]
    assert math.isclose(along.max(), shape.x_t + shape.b1, rel_tol=1e-6)
    assert math.isclose(along.min(), shape.x_t - shape.b1, rel_tol=1e-6, abs_tol=1e-9)


def test_plot_run_and_comparison_from_core_runs(tmp_path):
    scenario = paper_scenarios()['head_on_drift_right']
    runs = {}
    for m in ('opinion', 'proposed'):
        p = Params().with_values({'method': m})
        runs[m] = simulate(scenario, p)
    plots.plot_run(runs['proposed'], tmp_path / 'run.png')
    plots.plot_comparison(runs, tmp_path / 'cmp.png', title='two methods')
    for name in ('run.png', 'cmp.png'):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 5000


def test_the_drawn_oval_is_the_held_one_else_the_one_facing_the_robot():
    params, robot, human = Params(), (-2.0, 0.0), (1.0, 0.5)
    xs, ys = plots.oval_drawn(robot, human, (0.7, 1.1, 0.4), params)
    shape = OvalShape.from_params(params.oval)
    from dataclasses import replace
    from friwalk_socnav.core.oval import boundary
    want = boundary(1.0, 0.5, 0.7, replace(shape, b1=1.1, x_t=0.4))
    np.testing.assert_allclose((xs, ys), want)
    facing = plots.oval_drawn(robot, human, (math.nan,) * 3, params)
    np.testing.assert_allclose(facing, plots.oval_at(robot, human, params.oval))
    np.testing.assert_allclose(plots.oval_drawn(robot, human, None, params), facing)


def test_the_stages_that_decided_are_marked_along_the_path_with_their_share():
    t, robot, hum, inside, _, _ = straight_run()
    reasons = ['field'] * 30 + ['filter:slow'] * 15 + ['loop:human_too_close'] * 5
    fig, ax = plt.subplots()
    plots._draw_xy(ax, robot, hum, inside, None, t=t, reasons=reasons)
    labels = [line.get_label() for line in ax.get_lines()]
    assert 'decided by filter:slow (30 %)' in labels
    assert 'decided by loop:human_too_close (10 %)' in labels
    assert not any('decided by field' in label for label in labels)
    plt.close(fig)
