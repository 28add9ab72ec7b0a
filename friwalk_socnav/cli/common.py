"""
What the evaluate subcommands share (compare, scenario, crowd, peers, frontier).

The method names and the paper's Table I, the usage error every command reports in one line,
deterministic JSON output (floats rounded to ROUND_DIGITS decimals, sorted keys), the
--humans/--protocol arguments and their scenario sets, the tracking-noise option, the planner
YAML, the results document and the note on the front-steered walker every method drives.
"""
import argparse
from dataclasses import asdict, replace
import hashlib
import json
import math
import os

from friwalk_socnav import installed_version
from friwalk_socnav.core.kinematics import FRIWALK_LIMITS
from friwalk_socnav.core.metrics import summarize
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import HUMAN_CHOICES, protocol_scenarios, PROTOCOLS
from friwalk_socnav.core.tracking_noise import parse_tracking_noise, TrackingNoise
from friwalk_socnav.param_files import load_params_yaml

METHODS = ('opinion', 'ovals', 'proposed')
ROUND_DIGITS = 6
# The paper's Table I (10 random scenarios): path increase [%], mean minimum distance [m].
PAPER_TABLE = {
    'opinion': {'path_increase_pct_mean': 2.9294, 'min_distance_mean': 0.4408},
    'ovals': {'path_increase_pct_mean': 5.2035, 'min_distance_mean': 0.8283},
    'proposed': {'path_increase_pct_mean': 4.2949, 'min_distance_mean': 0.6117},
}
METHOD_NAMES = {'opinion': 'opinion dynamics', 'ovals': 'potential fields (ovals)',
                'proposed': 'proposed'}


class UsageError(Exception):
    """Bad input found after argument parsing; main() prints it and exits with 2."""


def clean(obj, digits=ROUND_DIGITS):
    """
    Return a JSON-ready copy of `obj`.

    Floats rounded to `digits` decimals, -0.0 -> 0.0, NaN/inf -> None, tuples -> lists,
    numpy scalars -> Python numbers, dict keys -> str.
    """
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, dict):
        return {str(k): clean(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v, digits) for v in obj]
    if hasattr(obj, 'item') and not isinstance(obj, (int, float)):
        obj = obj.item()
        if isinstance(obj, bool):
            return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        if not math.isfinite(obj):
            return None
        value = round(obj, digits)
        return 0.0 if value == 0.0 else value
    raise TypeError(f'cannot write {type(obj).__name__} to JSON')


def write_json(path, obj):
    """Write `obj` (already clean) with sorted keys and a final newline."""
    text = json.dumps(obj, sort_keys=True, indent=2, allow_nan=False) + '\n'
    with open(path, 'w', encoding='utf-8') as fh:
        fh.write(text)
    return path


def prepare_out(path):
    """Create the output directory; UsageError naming it when impossible."""
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise UsageError(f'cannot create output directory {path}: {exc.strerror}') from None
    if not os.path.isdir(path):
        raise UsageError(f'output path {path} is not a directory')
    return path


def add_protocol_arguments(parser, default=True):
    """
    Add --humans and --protocol (core.scenarios: HUMAN_CHOICES, PROTOCOLS).

    default=False leaves them None when not given, for commands where they may not apply.
    """
    parser.add_argument('--humans', choices=HUMAN_CHOICES, default='unaware' if default else None,
                        help='human model of the protocol: unaware (walks straight), reactive '
                        '(social force), erratic (wandering heading), mix (drawn per human) '
                        '(unaware)')
    parser.add_argument('--protocol', choices=tuple(PROTOCOLS),
                        default='single' if default else None,
                        help="single: the paper's Table I, one human timed to collide; "
                        'several: 2-5 humans converging on the path (single)')


def protocol_set(protocol, n, seed, humans):
    """(scenarios, protocol parameters) of `evaluate compare`/`peers`/`frontier`."""
    return protocol_scenarios(protocol, n, seed, humans), PROTOCOLS[protocol]


def protocol_title(protocol, humans, n, seed):
    """Say which scenarios a table is about, e.g. 'Table I protocol: 10 random scenarios'."""
    kind = 'Table I protocol' if protocol == 'single' else \
        'Several-humans protocol (2-5 humans converging on the path)'
    who = '' if humans == 'unaware' else f', {humans} humans'
    return f'{kind}: {n} random scenarios, seed {seed}{who}'


def walker_note(doc=None):
    """
    One line on the simulated walker, for the tables: the same for every method.

    With doc (a results or frontier document) recording a tracking noise, a second sentence
    says what the planners saw.
    """
    walker = FRIWALK_LIMITS
    note = (f'Every method drives the same front-steered FriWalk: |omega| <= v '
            f'tan({walker.steering_max:g} rad) / {walker.wheelbase:g} m, no turning on the '
            f'spot, v <= {walker.v_max:g} m/s, |dv/dt| <= {walker.accel_max:g} m/s^2, '
            f'|omega| <= {walker.omega_max:g} rad/s.')
    noise = (doc or {}).get('tracking_noise')
    if noise:
        note += (f' Every method sees the humans with tracking noise ('
                 f'{TrackingNoise(**noise).describe()}); the metrics use the true positions.')
    return note


def tracking_noise_argument(text):
    """Parse --tracking-noise: SWAY[,SIGMA[,FREQUENCY]] (m, m, Hz) -> TrackingNoise or None."""
    try:
        noise = parse_tracking_noise(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return noise if noise.active else None     # '0': exact poses, recorded as such


def with_tracking_noise(scenarios, noise, seed=None):
    """
    Return the scenarios with their humans tracked through `noise` (None: as they are).

    seed: the noise's seed (the command's --seed, so that another scenario seed also draws
    other noise), or None to keep noise.seed.
    """
    if noise is None:
        return scenarios
    if seed is not None:
        noise = replace(noise, seed=seed)
    return [replace(sc, tracking_noise=noise) for sc in scenarios]


def noise_document(noise):
    """Return the tracking_noise field of a results document: the model's fields, or None."""
    return None if noise is None else asdict(noise)


def load_params(path):
    """Params from the planner YAML (`--params`), or the defaults."""
    if path is None:
        return Params()
    if not os.path.isfile(path):
        raise UsageError(f'parameter file {path} does not exist')
    try:
        return load_params_yaml(path)
    except ValueError as exc:   # ParameterError is a ValueError
        msg = str(exc)
        raise UsageError(msg if path in msg else f'{path}: {msg}') from None


def results_document(scenarios, per_method, params, extra):
    """Build the results.json content shared by compare and crowd (and peers)."""
    doc = {
        'package_version': installed_version(),
        'parameters': params.flat(),
        'tracking_noise': noise_document(scenarios[0].tracking_noise if scenarios else None),
        'methods': {m: summarize(runs) for m, runs in per_method.items()},
        'scenarios': [
            {'name': sc.name, 'description': sc.description,
             'methods': {m: per_method[m][k] for m in per_method}}
            for k, sc in enumerate(scenarios)],
    }
    doc.update(extra)
    return clean(doc)


def file_sha256(path):
    h = hashlib.sha256()
    with open(path, 'rb') as fh:
        for block in iter(lambda: fh.read(1 << 16), b''):
            h.update(block)
    return h.hexdigest()
