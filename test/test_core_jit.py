"""The compiled kernels (core/jit.py) compute what the same source computes as plain Python."""
import json
import math
import os
import shutil
import subprocess
import sys

from friwalk_socnav.core.guard import local_clearance, nominal_clearance
from friwalk_socnav.core.kinematics import (FRIWALK_LIMITS, heading_rollout, sinc,
                                            unicycle_advance)
from friwalk_socnav.core.opinion import wrap
from friwalk_socnav.core.oval import bounded, OvalShape, world_field
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.safety_filter import clearances, field_rollout
from friwalk_socnav.core.speed_plan import least_distance, VORTEX_COLUMNS
from friwalk_socnav.core.types import BodyState
from friwalk_socnav.core.yielding import closest_approach
import numpy as np
import pytest

CASES = 300


def inputs(seed=7):
    """Deterministic inputs of every kernel: field points, angles, vectors and rollouts."""
    rng = np.random.default_rng(seed)
    shape = OvalShape.from_params(Params().oval)
    against = OvalShape(shape.b1, shape.b2, shape.nu, shape.x_t, shape.alpha1, shape.alpha2,
                        alpha2_against=0.3 * shape.alpha2)
    fields = []
    for k in range(CASES):
        s = (shape, against)[k % 2]
        e = rng.uniform(-math.pi, math.pi)
        fields.append([*rng.uniform(-4.0, 4.0, 4), math.cos(e), math.sin(e),
                       float(rng.choice([-1.0, 1.0])), float(rng.uniform(0.0, 2.0)), *s.args])
    # unknown values (a person's position or velocity not a number): NaN in, as in Python
    fields += [[math.nan] + fields[0][1:], fields[1][:2] + [math.nan] + fields[1][3:],
               fields[2][:6] + [math.nan] + fields[2][7:]]
    angles = list(rng.uniform(-60.0, 60.0, CASES)) + [k * math.pi for k in range(-9, 10)]
    angles += [math.nan, math.inf, -math.inf]
    vectors = [list(rng.uniform(-3.0, 3.0, 2)) + [float(rng.uniform(-0.5, 2.0))]
               for _ in range(CASES)]
    c = Params().controller
    rollouts = []
    for k in range(60):
        n = int(rng.integers(0, 12))
        humans = np.column_stack((rng.uniform(0.5, 8.0, n), rng.uniform(-3.0, 3.0, n),
                                  rng.uniform(-1.0, 1.0, n), rng.uniform(-1.0, 1.0, n)))
        vortices = [[i, math.cos(a), math.sin(a), float(rng.choice([-1.0, 1.0])),
                     float(rng.uniform(0.3, 1.5)), *shape.args]
                    for i, a in zip(range(min(n, 2)), rng.uniform(-math.pi, math.pi, 2))]
        cap = float(rng.choice([0.0, c.v_min, 0.5, c.v_max]))
        rollouts.append({
            'pose': [0.0, float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-0.5, 0.5)),
                     float(rng.uniform(0.0, c.v_max)), 6.0, 0.0],
            'humans': humans.tolist(), 'vortices': vortices,
            'numbers': [cap, c.k_att, c.vortex_bound * c.k_att, c.v_max, c.v_min,
                        c.heading_slowdown, c.omega_max, c.turn_per_speed, c.k_theta,
                        c.goal_tolerance, 1.0],
            'steps': 20 + 30 * (k % 2)})
    for k, column in enumerate((0, 1, 2)):      # a person with a NaN position or velocity
        nan_row = dict(rollouts[k + 1], humans=[list(h) for h in rollouts[k + 1]['humans']])
        if nan_row['humans']:
            nan_row['humans'][0][column] = math.nan
        rollouts.append(nan_row)
    arcs = []
    for k in range(40):
        n = int(rng.integers(1, 8))
        times = np.linspace(0.25, 2.5, 10)
        v, omega = float(rng.uniform(0.0, 0.7)), float(rng.uniform(-1.2, 1.2))
        arcs.append({
            'pose': list(rng.uniform(-1.0, 1.0, 3)), 'arc': [v, omega],
            'humans': np.column_stack((rng.uniform(-4.0, 4.0, (n, 2)),
                                       rng.uniform(-1.2, 1.2, (n, 2)))).tolist(),
            'times': times.tolist(), 'offsets': rng.uniform(-2.0, 2.0, (2, 6, 10)).tolist(),
            'growth': (rng.uniform(0.0, 0.4, n) if k % 2 else np.zeros(0)).tolist(),
            'margins': (rng.uniform(0.0, 0.5, (n, 10)) if k % 2 else np.zeros((0, 0))).tolist(),
            'speeds': list(np.linspace(0.7, 0.0, 9))})
    sincs = [0.0, 1e-5, -3e-5, 1e-4, 0.5, -2.0, 7.0]
    walks = []
    for k in range(30):
        plans = int(rng.integers(1, 12))
        heading = rng.uniform(-3.0, 3.0, plans)
        heading[rng.random(plans) < 0.3] = math.nan            # arcs
        walks.append({
            'pose': list(rng.uniform(-1.0, 1.0, 3)), 'v0': float(rng.uniform(0.0, 0.7)),
            'v': rng.uniform(0.0, 0.7, plans).tolist(), 'heading': heading.tolist(),
            'omega': rng.uniform(-1.2, 1.2, plans).tolist(),
            'cap': (np.where(rng.random(plans) < 0.5, math.inf,
                             rng.uniform(0.1, 1.0, plans)) if k % 2 else None),
            'command': [float(rng.uniform(0.0, 0.7)), float(rng.uniform(-1.5, 1.5))]})
        if walks[-1]['cap'] is not None:
            walks[-1]['cap'] = walks[-1]['cap'].tolist()
    return {'fields': fields, 'angles': angles, 'vectors': vectors, 'rollouts': rollouts,
            'arcs': arcs, 'sincs': sincs, 'walks': walks}


def outputs(case):
    """Every kernel's results on inputs() (world_field, wrap, bounded, least_distance)."""
    rolled = []
    for r in case['rollouts']:
        humans = np.ascontiguousarray(np.array(r['humans'], dtype=float).reshape(-1, 4))
        vortices = np.array(r['vortices'], dtype=float).reshape(-1, VORTEX_COLUMNS)
        rolled.append(least_distance(*r['pose'], humans, vortices, *r['numbers'], r['steps'],
                                     -math.inf))
    guard, approaches = [], []
    for a in case['arcs']:
        humans = np.array(a['humans'], dtype=float)
        times = np.array(a['times'], dtype=float)
        ox, oy = (np.ascontiguousarray(o) for o in np.array(a['offsets'], dtype=float))
        margins = (np.array(a['margins'], dtype=float) if a['margins']
                   else np.zeros((0, 0)))
        guard.append([nominal_clearance(*a['pose'], *a['arc'], humans, times,
                                        np.array(a['growth'], dtype=float), 0.5),
                      *local_clearance(*a['pose'], ox, oy, humans, times, margins).tolist()])
        c, t = closest_approach(a['pose'][0], a['pose'][1], a['pose'][2], a['speeds'], humans,
                                4.0)
        approaches.append(c.ravel().tolist() + t.ravel().tolist())
    walked = []
    for w in case['walks']:
        px, py = heading_rollout(*w['pose'], w['v0'], w['v'], w['heading'], 5.0, 0.2, 25,
                                 FRIWALK_LIMITS, w['omega'], w['cap'])
        robot = BodyState(*w['pose'])
        fx, fy = field_rollout(robot, w['v0'], w['v'][0], w['heading'][0] if not
                               math.isnan(w['heading'][0]) else 0.0, 5.0, 0.2, 25,
                               FRIWALK_LIMITS)
        step = unicycle_advance(*w['pose'], w['v0'], *w['command'], 0.02, 0.0, 0.7, 1.0, 1.2,
                                1.2, 0.6, True)
        humans = np.array(case['arcs'][len(walked)]['humans'], dtype=float)
        times = 0.2 * np.arange(1, 26)
        rates = np.linspace(0.0, 0.3, len(humans)) if len(walked) % 2 else None
        clear = clearances(px, py, humans, times, rates, 0.5)
        walked.append(px.ravel().tolist() + py.ravel().tolist() + fx.ravel().tolist() +
                      fy.ravel().tolist() + list(step) + clear.tolist())
    return {'fields': [list(world_field(*f)) for f in case['fields']],
            'angles': [wrap(a) for a in case['angles']],
            'vectors': [list(bounded(*v)) for v in case['vectors']],
            'rollouts': rolled, 'guard': guard, 'approaches': approaches,
            'sincs': [sinc(x) for x in case['sincs']], 'walks': walked}


def plain_python_outputs():
    """Compute outputs() in a process with NUMBA_DISABLE_JIT=1: the source run as Python."""
    env = dict(os.environ, NUMBA_DISABLE_JIT='1')
    here = os.path.dirname(os.path.abspath(__file__))
    code = (f'import json, sys; sys.path.insert(0, {here!r}); '
            'from test_core_jit import inputs, outputs; json.dump(outputs(inputs()), sys.stdout)')
    done = subprocess.run([sys.executable, '-c', code], env=env, check=True,
                          capture_output=True, text=True, timeout=120)
    return json.loads(done.stdout)


@pytest.fixture(scope='module')
def both():
    return outputs(inputs()), plain_python_outputs()


def test_the_plain_python_run_is_not_compiled():
    env = dict(os.environ, NUMBA_DISABLE_JIT='1')
    code = 'from friwalk_socnav.core.oval import world_field; print(type(world_field).__name__)'
    done = subprocess.run([sys.executable, '-c', code], env=env, check=True,
                          capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == 'function'
    assert type(world_field).__name__ == 'CPUDispatcher'


def test_with_nowhere_to_cache_the_kernels_compile_and_warn_once():
    # numba finds no cache directory (a read-only install, no writable home): no locator
    code = ('import warnings; warnings.simplefilter("always"); '
            'import numba.core.caching as c; '
            'getattr(c, "CacheImpl", getattr(c, "_CacheImpl", None))._locator_classes = []; '
            'from friwalk_socnav.core.oval import world_field; '
            'print(world_field(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 1.0, '
            '2.5, 1.25, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0))')
    done = subprocess.run([sys.executable, '-c', code], check=True, capture_output=True,
                          text=True, timeout=120)
    assert done.stderr.count('CompileEveryStartWarning') == 1, done.stderr
    assert 'NUMBA_CACHE_DIR' in done.stderr
    fx, fy, level = eval(done.stdout)
    assert (fx, fy, level) == world_field(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 1.0,
                                          2.5, 1.25, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0)
    assert level > 0.0


ROLLOUT = """
import math
import numpy as np
from friwalk_socnav.core import jit
from friwalk_socnav.core.oval import OvalShape
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.speed_plan import least_distance, vortex_rows
c = Params().controller
vortex = vortex_rows([(0, 1.0, 0.0, -1.0, 1.0, OvalShape.from_params(Params().oval))])
print(jit.CACHE_DIR)
print(least_distance(0.0, 0.0, 0.0, 0.5, 6.0, 0.0, np.array([[3.0, 0.1, 0.0, 0.0]]), vortex,
                     0.5, c.k_att, c.vortex_bound * c.k_att, c.v_max, c.v_min,
                     c.heading_slowdown, c.omega_max, c.turn_per_speed, c.k_theta,
                     c.goal_tolerance, 1.0, 20, -math.inf))
"""


@pytest.mark.slow
def test_an_edit_of_one_kernel_module_recompiles_the_kernels_that_inline_it(tmp_path):
    # numba's own cache checks only the kernel's file: the rollout (speed_plan.py) would keep
    # the old oval field after an edit of oval.py. The cache is per content of core/ instead.
    package = tmp_path / 'friwalk_socnav'
    shutil.copytree(os.path.dirname(os.path.dirname(jit_module_file())), package,
                    ignore=shutil.ignore_patterns('__pycache__'))
    env = {k: v for k, v in os.environ.items() if k != 'NUMBA_CACHE_DIR'}
    env['PYTHONPATH'] = str(tmp_path)

    def run():
        out = subprocess.run([sys.executable, '-c', ROLLOUT], env=env, cwd=tmp_path,
                             check=True, capture_output=True, text=True,
                             timeout=300).stdout.split()
        return out[0], float(out[1])

    first_dir, with_field = run()
    assert first_dir.startswith(str(package / 'core' / '__pycache__' / 'numba-'))
    assert run() == (first_dir, with_field)         # loaded from the cache: the same
    oval = package / 'core' / 'oval.py'
    text = oval.read_text()
    rotated = '    return ex * f1 - ey * f2, ey * f1 + ex * f2, lv\n'
    assert text.count(rotated) == 1
    oval.write_text(text.replace(rotated, '    return 0.0 * f1, 0.0 * f2, lv\n'))
    second_dir, without_field = run()
    assert second_dir != first_dir and os.path.exists(first_dir)    # recent: kept
    os.utime(first_dir, (0, 0))                                     # long untouched
    assert run() == (second_dir, without_field)
    assert not os.path.exists(first_dir)                            # removed
    # the rollout sees the edited field: no swerve, straight 2 m at 0.5 m/s past the human
    assert with_field > 1.05
    assert without_field == pytest.approx(math.hypot(1.0, 0.1), abs=1e-9)


def jit_module_file():
    """Path of friwalk_socnav/core/jit.py as imported here."""
    from friwalk_socnav.core import jit
    return jit.__file__


def test_the_angle_wrap_is_the_ieee_remainder_exactly(both):
    compiled, plain = both
    assert [str(w) for w in compiled['angles']] == [str(w) for w in plain['angles']]
    assert [math.isnan(w) for w in compiled['angles'][-3:]] == [True, True, True]
    for a, w in zip(inputs()['angles'][:-3], compiled['angles']):
        r = math.remainder(a, 2.0 * math.pi)
        assert w == (math.pi if r == -math.pi else r)
        assert -math.pi < w <= math.pi


def test_the_field_and_its_bound_agree_to_the_last_bits(both):
    compiled, plain = both
    for key in ('fields', 'vectors'):
        for a, b in zip(compiled[key], plain[key]):
            assert a == pytest.approx(b, rel=1e-12, abs=1e-15, nan_ok=True)
    assert any(math.isnan(f[0]) for f in compiled['fields'])      # the NaN cases stay NaN
    # not all trivial: some points inside an oval, some outside, some bounds acting
    levels = [f[2] for f in compiled['fields']]
    assert min(levels) < 0.0 < max(levels)
    assert any(math.hypot(*v[:2]) > v[2] > 0.0 for v in inputs()['vectors'])


def test_the_guard_conflict_and_kinematics_kernels_agree(both):
    compiled, plain = both
    for key in ('guard', 'approaches', 'sincs', 'walks'):
        assert len(compiled[key]) == len(plain[key]) > 0
        for a, b in zip(compiled[key], plain[key]):
            assert a == pytest.approx(b, rel=1e-12, abs=1e-15)
    # the widened and the plain distances both occur, and some arcs come close
    assert min(min(g) for g in compiled['guard']) < 0.3


def test_the_rollouts_agree(both):
    compiled, plain = both
    assert len(compiled['rollouts']) == 63
    for a, b in zip(compiled['rollouts'], plain['rollouts']):
        assert a == pytest.approx(b, rel=1e-9, nan_ok=True)
    finite = [d for d in compiled['rollouts'] if d < math.inf]
    assert len(finite) > 40 and min(finite) < 0.5 < max(finite)
