"""
Tracking noise of the humans' mocap poses, for simulation (no ROS, numpy only).

The simulator hands the planner exact poses. A motion-capture marker on a walking person is
not exact: it sways across the walking direction with the gait, once per stride, and the
tracker adds a little white noise. A run with TrackingNoise sees each human at

    p_seen(t) = p(t) + A sin(2 pi f t + phi) n(yaw) + e(t),   e ~ N(0, sigma^2 I)      [m]

with n(yaw) = (-sin yaw, cos yaw) the body's left normal, A [m] the sway amplitude, f [Hz]
the stride frequency, phi [rad] a phase drawn per body, sigma [m] the white noise per axis.
The velocities the planner gets are then estimated from these positions as always
(core.velocity.Perception): a 2 cm sway at 0.9 Hz alone swings the estimated velocity by
about 0.1 m/s across the walking direction. The robot's own pose is left exact (its rigid
body sits on the walker's frame), and so is a second walker of the two-agent mode.

Deterministic: the draws of a body come from numpy default_rng((seed, crc32(run), crc32(body
key))), so the same scenario and seed give the same noise whatever the method or the process.
"""
from dataclasses import dataclass
import math
import zlib

import numpy as np

EXACT_BODIES = ('robot', 'agent')    # keys of bodies the noise leaves alone


@dataclass(frozen=True)
class TrackingNoise:
    """
    Noise model of the humans' tracked positions (see the module docstring).

    sway: amplitude A of the gait sway across the walking direction [m]; frequency: stride
    frequency f [Hz]; sigma: white noise per axis [m]; seed: the draws' seed.
    """

    sway: float = 0.02
    frequency: float = 0.9
    sigma: float = 0.002
    seed: int = 0

    def __post_init__(self):
        for name in ('sway', 'frequency', 'sigma'):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0.0:
                raise ValueError(f'tracking noise {name} = {value!r}: must be a finite '
                                 'number >= 0')
        if self.frequency <= 0.0 and self.sway > 0.0:
            raise ValueError(f'tracking noise frequency = {self.frequency!r}: must be > 0 '
                             'with a sway')
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f'tracking noise seed = {self.seed!r}: must be an integer >= 0')

    @property
    def active(self):
        """Return True when the model moves any position (sway or sigma > 0)."""
        return self.sway > 0.0 or self.sigma > 0.0

    def describe(self):
        """One line for tables: 'gait sway 0.02 m at 0.9 Hz, white noise 0.002 m (seed 0)'."""
        return (f'gait sway {self.sway:g} m at {self.frequency:g} Hz, white noise '
                f'{self.sigma:g} m (seed {self.seed})')


def _crc(text):
    return zlib.crc32(str(text).encode('utf-8'))


class NoisyTracker:
    """The noise of one run: `seen(key, state, t)` returns the state as the tracker gives it."""

    def __init__(self, noise, run_name=''):
        """noise: TrackingNoise (or None: exact poses); run_name: salts the draws per run."""
        self.noise = noise
        self._salt = _crc(run_name)
        self._bodies = {}

    def _body(self, key):
        body = self._bodies.get(key)
        if body is None:
            rng = np.random.default_rng((self.noise.seed, self._salt, _crc(repr(key))))
            body = self._bodies[key] = (rng, float(rng.uniform(0.0, 2.0 * math.pi)))
        return body

    def seen(self, key, state, t):
        """Return the BodyState `state` of body `key` at time t [s] with its position noise."""
        noise = self.noise
        if noise is None or not noise.active or key in EXACT_BODIES:
            return state
        rng, phase = self._body(key)
        offset = noise.sway * math.sin(2.0 * math.pi * noise.frequency * t + phase)
        ex, ey = rng.normal(0.0, noise.sigma, 2) if noise.sigma > 0.0 else (0.0, 0.0)
        return state._replace(x=state.x - offset * math.sin(state.yaw) + float(ex),
                              y=state.y + offset * math.cos(state.yaw) + float(ey))


def parse_tracking_noise(text, seed=0):
    """
    Parse 'SWAY[,SIGMA[,FREQUENCY]]' (m, m, Hz) into a TrackingNoise; e.g. '0.02,0.002'.

    '0' is no noise.

    Raises ValueError naming the problem.
    """
    parts = [p.strip() for p in str(text).split(',')]
    if not 1 <= len(parts) <= 3 or not all(parts):
        raise ValueError(f"tracking noise '{text}': expected SWAY[,SIGMA[,FREQUENCY]] in m, m, "
                         'Hz, e.g. 0.02,0.002')
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"tracking noise '{text}': not numbers (expected SWAY[,SIGMA"
                         '[,FREQUENCY]] in m, m, Hz)') from None
    names = ('sway', 'sigma', 'frequency')
    kwargs = dict(zip(names, values))
    kwargs.setdefault('sigma', 0.0)
    return TrackingNoise(seed=seed, **kwargs)
