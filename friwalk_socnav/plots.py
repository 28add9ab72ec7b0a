"""
Figures in the style of the paper (matplotlib, Agg backend: no screen needed).

- `plot_trajectories(...)`: the Fig. 3 layout from plain arrays (walker red, each human its
  own colour and name, targets as stars, start points as dots, marks every TIME_MARK s, the
  walker's line dashed while it is inside a limit cycle, the closest approach as a black
  segment with its distance and time, one oval drawn at a representative moment; opinion z
  and attention u over time on the right). The ROS and bag shells call this one directly with
  what they recorded, so every figure of a run reads the same.
- `plot_run(run, path)`: the same for a core `simulation.Run`.
- `plot_comparison(runs_by_method, path)`: the Fig. 4 layout, one panel per method on the
  same scenario.
- `plot_frontier(doc, path)`: path increase against mean minimum distance, one curve per
  method through its knob values (the content of `evaluate frontier`'s frontier.json).

All positions are world-frame metres, times seconds. Plotting stays out of the core.
"""
from dataclasses import replace
import math

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from .core.oval import boundary, OvalShape  # noqa: E402
from .core.params import Params  # noqa: E402

ROBOT = 'tab:red'
HUMAN = 'tab:blue'
HUMAN_COLORS = ('tab:blue', 'tab:green', 'tab:purple', 'tab:brown', 'tab:cyan', 'tab:olive',
                'tab:pink', 'tab:gray')
"""One colour per human, by column (the walker keeps red; the colours repeat after eight)."""
REASON_COLORS = ('tab:orange', 'tab:purple', 'black', 'tab:olive', 'tab:cyan', 'tab:pink')
"""Marker colours of the stages that decided a command, other than the field (by name)."""
UNMARKED = ('field', 'loop:at_goal')
"""Reasons not marked along the path (the field drives most of every run)."""
TIME_MARK = 2.0
"""Period of the time marks along the paths [s]."""
METHOD_TITLES = {'opinion': 'opinion dynamics', 'ovals': 'oval limit cycles',
                 'proposed': 'proposed (opinion + ovals)'}


def _segments(mask):
    """(start, stop, value) of the runs of equal values in a boolean mask."""
    mask = np.asarray(mask, dtype=bool)
    if mask.size == 0:
        return []
    edges = np.flatnonzero(np.diff(mask.astype(int))) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [mask.size]))
    return [(int(a), int(b), bool(mask[a])) for a, b in zip(starts, stops)]


def _draw_robot_path(ax, robot_xy, inside, label='walker'):
    """Robot line: solid outside the limit cycles, dashed inside (segments share endpoints)."""
    robot_xy = np.asarray(robot_xy, dtype=float)
    if inside is None:
        inside = np.zeros(len(robot_xy), dtype=bool)
    drawn = set()
    for a, b, is_in in _segments(inside):
        seg = robot_xy[a:min(b + 1, len(robot_xy))]
        name = f'{label} (inside a limit cycle)' if is_in else label
        ax.plot(seg[:, 0], seg[:, 1], color=ROBOT, lw=1.8, ls='--' if is_in else '-',
                label=None if name in drawn else name)
        drawn.add(name)
    if len(robot_xy):
        ax.plot(*robot_xy[0], 'o', color=ROBOT, ms=5)


def human_color(i):
    """Return the colour of human column i."""
    return HUMAN_COLORS[i % len(HUMAN_COLORS)]


def _draw_humans(ax, humans_xy, human_goals=None, names=None):
    humans_xy = np.asarray(humans_xy, dtype=float).reshape(
        (len(humans_xy), -1, 2)) if len(humans_xy) else np.zeros((0, 0, 2))
    for i in range(humans_xy.shape[1]):
        xy = humans_xy[:, i, :]
        ok = np.isfinite(xy).all(axis=1)
        if not ok.any():
            continue
        name = names[i] if names is not None and i < len(names) else f'human {i + 1}'
        ax.plot(xy[:, 0], xy[:, 1], color=human_color(i), lw=1.2, label=name)
        k = int(np.flatnonzero(ok)[0])
        ax.plot(*xy[k], 'o', color=human_color(i), ms=4)
    for i, g in enumerate(human_goals or ()):
        if g is not None:
            ax.plot(g[0], g[1], '*', color=human_color(i), ms=11)


def _time_marks(ax, t, robot_xy, humans_xy):
    """Dots every TIME_MARK s on every path, the walker's labelled with the time."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return
    marks = np.arange(t[0] + TIME_MARK, t[-1], TIME_MARK)
    steps = np.searchsorted(t, marks)
    steps = steps[steps < len(robot_xy)]
    rob = np.asarray(robot_xy, dtype=float)
    ax.plot(rob[steps, 0], rob[steps, 1], '.', color='black', ms=5,
            label=f'every {TIME_MARK:g} s')
    for k in steps:
        ax.annotate(f'{t[k] - t[0]:.0f} s', rob[k], xytext=(3, 3), textcoords='offset points',
                    fontsize=6)
    hum = np.asarray(humans_xy, dtype=float)
    if hum.size:
        hum = hum.reshape(len(hum), -1, 2)
        for i in range(hum.shape[1]):
            xy = hum[steps, i]
            ok = np.isfinite(xy).all(axis=1)
            ax.plot(xy[ok, 0], xy[ok, 1], '.', color=human_color(i), ms=4)


def _draw_reasons(ax, robot_xy, reasons):
    """Mark the walker's positions where a stage other than the field decided the command."""
    if reasons is None:
        return
    rob = np.asarray(robot_xy, dtype=float)
    n = min(len(rob), len(reasons))
    names = sorted({r for r in reasons[:n] if r not in UNMARKED})
    for j, name in enumerate(names):
        at = [k for k in range(n) if reasons[k] == name]
        ax.plot(rob[at, 0], rob[at, 1], 'x', color=REASON_COLORS[j % len(REASON_COLORS)],
                ms=3, mew=0.8, label=f'decided by {name} ({100.0 * len(at) / n:.0f} %)')


def closest_approach(robot_xy, humans_xy):
    """(step k, human column i, distance [m]) of the closest approach, or None."""
    hum = np.asarray(humans_xy, dtype=float)
    rob = np.asarray(robot_xy, dtype=float)
    if hum.size == 0 or rob.size == 0:
        return None
    hum = hum.reshape(len(hum), -1, 2)
    d = np.hypot(hum[..., 0] - rob[:, None, 0], hum[..., 1] - rob[:, None, 1])
    d = np.where(np.isfinite(d), d, np.inf)
    k, i = np.unravel_index(int(np.argmin(d)), d.shape)
    return (int(k), int(i), float(d[k, i])) if np.isfinite(d[k, i]) else None


def _draw_xy(ax, robot_xy, humans_xy, inside, goal, human_goals=None, oval=None, moment=None,
             adjustable='datalim', t=None, names=None, reasons=None):
    """Draw the trajectory panel shared by both figures."""
    _draw_humans(ax, humans_xy, human_goals, names)
    _draw_robot_path(ax, robot_xy, inside)
    _draw_reasons(ax, robot_xy, reasons)
    ax.plot([], [], 'o', color='0.4', ms=4, label='start')
    if goal is not None:
        ax.plot(goal[0], goal[1], '*', color=ROBOT, ms=14, label='target (humans: theirs)')
    if t is not None:
        _time_marks(ax, t, robot_xy, humans_xy)
    closest = closest_approach(robot_xy, humans_xy)
    if closest is not None:
        k, i, d = closest
        a, b = np.asarray(robot_xy, dtype=float)[k], np.asarray(humans_xy, dtype=float)[k, i]
        when = '' if t is None else f' at {t[k] - t[0]:.1f} s'
        ax.plot([a[0], b[0]], [a[1], b[1]], '-', color='black', lw=1.2,
                label=f'closest approach {d:.2f} m{when}')
    if oval is not None:
        when = '' if t is None or moment is None else f' at {t[moment] - t[0]:.1f} s'
        ax.plot(oval[0], oval[1], color='0.35', lw=1.0, ls=':', label=f'limit cycle{when}')
    if moment is not None and 0 <= moment < len(robot_xy):
        ax.plot(*np.asarray(robot_xy)[moment], 's', color=ROBOT, ms=6, mfc='none',
                label='positions then' if oval is not None else None)
        hum = np.asarray(humans_xy, dtype=float)
        if hum.size:
            for i, xy in enumerate(hum[moment].reshape(-1, 2)):
                if np.isfinite(xy).all():
                    ax.plot(*xy, 's', color=human_color(i), ms=6, mfc='none')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_aspect('equal', adjustable=adjustable)
    ax.grid(True, alpha=0.3)


def plot_trajectories(t, robot_xy, humans_xy, inside, z, u, goal, path, title='', oval=None,
                      moment=None, human_goals=None, human_names=None, reasons=None):
    """
    Write a Fig. 3 style figure to `path` (png, pdf, svg: by extension).

    t: (T,) [s]; robot_xy: (T, 2) [m]; humans_xy: (T, N, 2) [m], NaN where absent;
    inside: (T,) bool, the robot inside some limit cycle (its line is dashed there) or None;
    z, u: (T,) opinion and attention (or None to leave the panels empty); goal: robot's target
    (x, y) [m] or None; oval: (xs, ys) [m] of one limit cycle to draw (e.g. core
    oval.boundary(...)) or None; moment: index into the arrays where the oval was taken (robot
    and humans get a square marker there); human_goals: targets (x, y) of the humans, or None;
    human_names: the legend's name of each human column (default 'human 1', ...); reasons:
    (T,) the stage that decided each command (Tick.decided_by), marked along the path where
    it is not the field.
    """
    fig = plt.figure(figsize=(10.5, 4.8))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.6, 1.0), hspace=0.35, wspace=0.25)
    ax = fig.add_subplot(grid[:, 0])
    _draw_xy(ax, robot_xy, humans_xy, inside, goal, human_goals, oval, moment, t=t,
             names=human_names, reasons=reasons)
    ax.legend(loc='upper left', bbox_to_anchor=(0.0, -0.13), fontsize=7, ncol=3, frameon=False)
    ax.set_title(title or 'trajectories')
    t = np.asarray(t, dtype=float)
    for row, (values, name) in enumerate(((z, 'opinion z'), (u, 'attention u'))):
        sub = fig.add_subplot(grid[row, 1])
        if values is not None and len(values):
            sub.plot(t[:len(values)], values, color=ROBOT, lw=1.4)
            if moment is not None and 0 <= moment < len(values):
                sub.axvline(t[moment], color='0.5', lw=0.8, ls=':')
        sub.set_ylabel(name)
        sub.grid(True, alpha=0.3)
        if row == 1:
            sub.set_xlabel('t [s]')
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)
    return path


def representative_moment(robot_xy, humans_xy, inside):
    """
    Index k and nearest human i for the oval drawing, or (None, None) with no human.

    The moment of closest approach among the steps where the robot is inside a limit cycle
    (all steps if it never is).
    """
    hum = np.asarray(humans_xy, dtype=float)
    rob = np.asarray(robot_xy, dtype=float)
    if hum.size == 0 or rob.size == 0:
        return None, None
    d = np.hypot(hum[..., 0] - rob[:, None, 0], hum[..., 1] - rob[:, None, 1])
    d = np.where(np.isfinite(d), d, np.inf)
    steps = np.flatnonzero(np.asarray(inside, dtype=bool)) if inside is not None else []
    if len(steps) == 0:
        steps = np.arange(len(rob))
    closest = d[steps].min(axis=1)
    if not np.isfinite(closest).any():
        return None, None
    k = int(steps[int(np.argmin(closest))])
    return k, int(np.argmin(d[k]))


def oval_at(robot_xy, human_xy, oval_params, u=None, u_max=None):
    """
    Limit-cycle points (xs, ys) [m] of the oval around `human_xy` facing `robot_xy`.

    The oval's axis is the human->robot direction. With oval_params.size_from_attention (the
    two-agent mode) the size follows the attention u (the paper's Fig. 5).
    """
    b1 = None
    if getattr(oval_params, 'size_from_attention', False) and u is not None and u_max:
        frac = min(max(u / u_max, 0.0), 1.0)
        b1 = oval_params.b1_min + (oval_params.b1_max - oval_params.b1_min) * frac
    shape = OvalShape.from_params(oval_params, b1=b1)
    yaw = math.atan2(robot_xy[1] - human_xy[1], robot_xy[0] - human_xy[0])
    return boundary(human_xy[0], human_xy[1], yaw, shape)


def oval_drawn(robot_xy, human_xy, held, params, u=None):
    """
    Points (xs, ys) [m] of the oval to draw around `human_xy`: the one the controller held.

    held: (axis yaw [rad], b1 [m], x_t [m]) as recorded by the simulation and by replay
    (core.controller_base.held_oval), NaN or None when none was held; then the oval facing
    the robot (`oval_at`). Every figure of a run draws its oval this way.
    """
    if held is not None and np.isfinite(held[0]):
        shape = replace(OvalShape.from_params(params.oval), b1=held[1], x_t=held[2])
        return boundary(human_xy[0], human_xy[1], held[0], shape)
    return oval_at(robot_xy, human_xy, params.oval, u, params.opinion.u_max)


def human_goals(scenario):
    """Targets (x, y) [m] of a scenario's second walker and humans (None: no target)."""
    goals = []
    if scenario is None:
        return goals
    if scenario.second_agent is not None:
        goals.append(tuple(scenario.second_agent['goal']))
    for h in scenario.humans:
        goals.append(tuple(h['goal']) if 'goal' in h else None)
    return goals


def _names(run):
    """Legend names of a core run's human columns (the second walker first)."""
    if run.scenario is None:
        return None
    agent = ['second walker'] if run.scenario.second_agent is not None else []
    return agent + [f'human {i + 1}' for i in range(len(run.scenario.humans))]


def _run_params(run, params):
    params = params if params is not None else Params()
    if run.scenario is not None and run.scenario.second_agent is not None:
        params = replace(params, oval=replace(params.oval, size_from_attention=True))
    return params


def plot_run(run, path, params=None, title=None):
    """Write a Fig. 3 style figure of a core simulation.Run (params: default Params())."""
    params = _run_params(run, params)
    robot_xy, humans_xy = run.robot[:, :2], run.humans[..., :2]
    k, i = representative_moment(robot_xy, humans_xy, run.inside)
    oval = None
    if k is not None:
        held = run.ovals[k, i] if run.ovals is not None else None
        oval = oval_drawn(robot_xy[k], humans_xy[k, i], held, params, u=run.u[k])
    name = run.scenario.name if run.scenario is not None else 'run'
    return plot_trajectories(run.t, robot_xy, humans_xy, run.inside, run.z, run.u,
                             run.scenario.goal if run.scenario is not None else None, path,
                             title or f'{name} ({METHOD_TITLES.get(run.method, run.method)})',
                             oval=oval, moment=k, human_goals=human_goals(run.scenario),
                             human_names=_names(run), reasons=run.reasons)


def plot_comparison(runs_by_method, path, title=None):
    """Fig. 4 style: one trajectory panel per method ({method: Run}) on the same scenario."""
    methods = list(runs_by_method)
    fig, axes = plt.subplots(1, max(len(methods), 1), figsize=(4.6 * max(len(methods), 1), 4.4),
                             squeeze=False)
    limits = []
    for ax, m in zip(axes[0], methods):
        run = runs_by_method[m]
        _draw_xy(ax, run.robot[:, :2], run.humans[..., :2], run.inside, run.scenario.goal,
                 None, adjustable='box')
        limits.append((ax.get_xlim(), ax.get_ylim()))
    if limits:
        xlim = (min(a[0][0] for a in limits), max(a[0][1] for a in limits))
        ylim = (min(a[1][0] for a in limits), max(a[1][1] for a in limits))
        for ax in axes[0][:len(methods)]:
            ax.set_xlim(*xlim)
            ax.set_ylim(*ylim)
    for ax, m in zip(axes[0], methods):
        run = runs_by_method[m]
        met = run.metrics
        ax.set_title(f'{METHOD_TITLES.get(m, m)}\n'
                     f"path {met['path_increase_pct']:+.2f} %, min dist "
                     f"{met['min_distance']:.2f} m", fontsize=9)
    axes[0][0].legend(loc='best', fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10, y=1.04)
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)
    return path


FRONTIER_COLORS = ('tab:red', 'tab:blue', 'tab:green', 'tab:purple', 'tab:orange', 'tab:brown')


def plot_frontier(doc, path, title=None, labels=None):
    """
    Frontier plot: mean path increase [%] (y) against mean minimum distance [m] (x).

    doc: frontier.json content (methods, methods_order, knobs); one curve per method through
    its knob values, each point labelled with its value and worst minimum distance [m], the
    shipped setting as a large star, points with collisions crossed with the count. labels:
    {method: legend name}.
    """
    from matplotlib.lines import Line2D
    labels = labels or {}
    fig, ax = plt.subplots(figsize=(8.0, 5.6))
    for k, m in enumerate(doc.get('methods_order') or sorted(doc['methods'])):
        color = FRONTIER_COLORS[k % len(FRONTIER_COLORS)]
        points = [e for e in doc['methods'][m] if e['min_distance_mean'] is not None
                  and e['path_increase_pct_mean'] is not None]
        x = [e['min_distance_mean'] for e in points]
        y = [e['path_increase_pct_mean'] for e in points]
        ax.plot(x, y, '-o', color=color, ms=5, lw=1.5,
                label=f"{labels.get(m, m)} ({doc['knobs'][m]})")
        for e, px, py in zip(points, x, y):
            worst = e['min_distance_min']
            note = f"{e['knob']:g}" + ('' if worst is None else f', worst {worst:.2f} m')
            ax.annotate(note, (px, py), xytext=(5, 4), textcoords='offset points', fontsize=7,
                        color=color)
            if e['default']:
                ax.plot(px, py, marker='*', ms=17, mfc=color, mec='black', mew=1.0, ls='',
                        zorder=5)
            if e['collisions']:
                ax.plot(px, py, marker='X', ms=11, mfc='none', mec='black', mew=1.6, ls='',
                        zorder=6)
                ax.annotate(f"{e['collisions']} coll.", (px, py), xytext=(5, -10),
                            textcoords='offset points', fontsize=7, color='black')
    handles, names = ax.get_legend_handles_labels()
    handles += [Line2D([], [], marker='*', ms=13, mfc='white', mec='black', ls=''),
                Line2D([], [], marker='X', ms=9, mfc='none', mec='black', mew=1.6, ls='')]
    names += ['shipped setting', 'with collisions']
    ax.legend(handles, names, loc='best', fontsize=8)
    ax.set_xlabel('mean minimum distance to a human [m]')
    ax.set_ylabel('mean path increase [%]')
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title, fontsize=9)
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)
    return path
