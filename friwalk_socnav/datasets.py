"""
Loader of the ETH / UCY pedestrian recordings (plain-text, the Trajectron++ copies).

File format: one observation a line, tab (or blank) separated, no header:
``frame_id  pedestrian_id  x  y`` with positions in metres in the recording's fixed world
frame. Frame ids step by 10 for 0.4 s (2.5 Hz), so the time of frame f is
``f * FRAME_PERIOD`` with FRAME_PERIOD = 0.04 s per frame id.

This module does file I/O only; the crowd-crossing windows are built from its output in
``friwalk_socnav.cli.evaluate``. Errors are ``DatasetError`` (a ValueError) naming the file
and, for a malformed line, its line number.
"""
from dataclasses import dataclass
import math

import numpy as np

from .core.simulation import Scenario

FRAME_PERIOD = 0.04   # s per unit of frame_id (frame ids step by 10 = 0.4 s)


class DatasetError(ValueError):
    """A pedestrian file cannot be read or is malformed; the message names file and line."""


@dataclass(frozen=True)
class Pedestrian:
    """One annotated pedestrian: times t [s] (strictly increasing), positions x, y [m]."""

    ped_id: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray

    def present(self, time):
        """Whether the annotation covers `time` [s] (a pedestrian is only seen while in view)."""
        return bool(self.t[0] <= time <= self.t[-1])

    def position(self, time):
        """Linearly interpolated (x, y) [m] at `time` [s] (clamped to the first/last sample)."""
        return float(np.interp(time, self.t, self.x)), float(np.interp(time, self.t, self.y))


def _ped_key(raw):
    """Pedestrian ids are written as floats ('12.0'); keep integers as plain '12'."""
    value = float(raw)
    return str(int(value)) if value.is_integer() else raw


def load_pedestrians(path, frame_period=FRAME_PERIOD):
    """
    Read an ETH/UCY file: list of Pedestrian sorted by id (numerically where possible).

    Raises DatasetError naming the file (and the line for a malformed one): unreadable file,
    a line without exactly 4 fields, a field that is not a finite number, a pedestrian seen
    twice in the same frame, an empty file.
    """
    try:
        with open(path, encoding='utf-8') as fh:
            lines = fh.readlines()
    except OSError as exc:
        raise DatasetError(f'cannot read pedestrian file {path}: {exc.strerror}') from None
    except UnicodeDecodeError:
        raise DatasetError(f'pedestrian file {path} is not a text file') from None
    tracks = {}
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith('#'):
            continue
        parts = text.split()
        if len(parts) != 4:
            raise DatasetError(f'{path}:{number}: expected 4 fields (frame_id pedestrian_id x y),'
                               f' got {len(parts)}')
        try:
            frame, ped, x, y = (float(v) for v in parts)
        except ValueError:
            raise DatasetError(f'{path}:{number}: fields must be numbers, got {text!r}') from None
        if not all(math.isfinite(v) for v in (frame, ped, x, y)):
            raise DatasetError(f'{path}:{number}: fields must be finite numbers, got {text!r}')
        key = _ped_key(parts[1])
        track = tracks.setdefault(key, {})
        if frame in track:
            raise DatasetError(f'{path}:{number}: pedestrian {key} appears twice in frame '
                               f'{parts[0]}')
        track[frame] = (x, y)
    if not tracks:
        raise DatasetError(f'pedestrian file {path} has no observations')

    def order(key):
        try:
            return (0, float(key), key)
        except ValueError:
            return (1, 0.0, key)
    out = []
    for key in sorted(tracks, key=order):
        frames = sorted(tracks[key])
        xy = np.array([tracks[key][f] for f in frames], dtype=float).reshape(-1, 2)
        out.append(Pedestrian(key, np.array(frames, dtype=float) * frame_period,
                              xy[:, 0], xy[:, 1]))
    return out


def time_span(pedestrians):
    """(first, last) annotated time [s] over all pedestrians."""
    return (min(float(p.t[0]) for p in pedestrians), max(float(p.t[-1]) for p in pedestrians))


# Crowd-crossing windows (doc/evaluation.md, "crowd window protocol") -----------------------

CROWD_PROTOCOL = {'duration': 40.0, 'path_length': 8.0, 'min_present_at_middle': 2,
                  'min_start_clearance': 1.0, 'max_draws': 1000}


def _window_track(ped, t0, t1):
    """
    Cut the samples of `ped` to the window [t0, t1] [s].

    Adds interpolated samples at the window's edges where the track goes on beyond them;
    returns None when fewer than 2 samples remain.
    """
    inside = (ped.t >= t0) & (ped.t <= t1)
    t, x, y = list(ped.t[inside]), list(ped.x[inside]), list(ped.y[inside])
    if ped.t[0] < t0 < ped.t[-1] and (not t or t[0] > t0):
        px, py = ped.position(t0)
        t, x, y = [t0] + t, [px] + x, [py] + y
    if ped.t[0] < t1 < ped.t[-1] and (not t or t[-1] < t1):
        px, py = ped.position(t1)
        t, x, y = t + [t1], x + [px], y + [py]
    if len(t) < 2:
        return None
    return t, x, y


def window_at(pedestrians, t0, phi, index=0, source='', protocol=CROWD_PROTOCOL, stats=None):
    """
    Build the crowd window starting at t0 [s] with crossing direction phi [rad].

    Returns the Scenario, or None when the window is excluded (see crowd_window). The robot's
    straight path of length path_length [m] (start c - L/2 dir, goal c + L/2 dir, heading phi)
    goes through the centroid c of the pedestrians present at the window's middle
    t0 + duration / 2. Humans: every pedestrian annotated in [t0, t0 + duration], replayed with
    times shifted so the window starts at 0 (one annotated at a single instant is dropped).
    stats: optional dict counting the exclusions by reason ('few_pedestrians',
    'blocked_start').
    """
    p = protocol
    half = 0.5 * p['path_length']
    t1, mid = t0 + p['duration'], t0 + 0.5 * p['duration']
    at_mid = [q.position(mid) for q in pedestrians if q.present(mid)]
    if len(at_mid) < p['min_present_at_middle']:
        _count(stats, 'few_pedestrians')
        return None
    cx = sum(a for a, _ in at_mid) / len(at_mid)
    cy = sum(b for _, b in at_mid) / len(at_mid)
    dx, dy = math.cos(phi), math.sin(phi)
    sx, sy = cx - half * dx, cy - half * dy
    if any(math.hypot(a - sx, b - sy) < p['min_start_clearance']
           for a, b in (q.position(t0) for q in pedestrians if q.present(t0))):
        _count(stats, 'blocked_start')
        return None
    humans = []
    for q in pedestrians:
        track = _window_track(q, t0, t1)
        if track is not None:
            t, x, y = track
            humans.append({'model': 'replay', 'name': f'ped_{q.ped_id}',
                           't': [v - t0 for v in t], 'x': x, 'y': y})
    return Scenario(f'crowd_{index:04d}', (sx, sy, phi), (cx + half * dx, cy + half * dy),
                    humans, p['duration'],
                    description=f'{source}: t0={t0:.2f} s, direction '
                                f'{math.degrees(phi):+.1f} deg, {len(humans)} pedestrians, '
                                f'{len(at_mid)} at the middle')


def crowd_window(pedestrians, rng, index=0, source='', protocol=CROWD_PROTOCOL, stats=None):
    """
    Draw one robot crossing of a recorded crowd with numpy Generator `rng`.

    A start time t0 is drawn uniformly in [first, last - duration] of the recording and a
    crossing direction phi uniformly in [-pi, pi); the window is built by window_at. A window
    is excluded, and redrawn from the same generator, when fewer than min_present_at_middle
    pedestrians are present at its middle or when a pedestrian present at t = 0 is within
    min_start_clearance [m] of the robot's start. Raises DatasetError after max_draws excluded
    windows in a row, or when the recording is shorter than the window. stats: see window_at.
    """
    p = protocol
    first, last = time_span(pedestrians)
    if last - first < p['duration']:
        raise DatasetError(f'{source or "recording"}: spans {last - first:.1f} s, shorter than '
                           f"the {p['duration']:.0f} s window")
    for _ in range(p['max_draws']):
        t0 = float(rng.uniform(first, last - p['duration']))
        phi = float(rng.uniform(-math.pi, math.pi))
        scenario = window_at(pedestrians, t0, phi, index, source, protocol, stats)
        if scenario is not None:
            return scenario
    raise DatasetError(f"{source or 'recording'}: no valid window in {p['max_draws']} draws "
                       f'(need >= {p["min_present_at_middle"]} pedestrians at the middle and a '
                       f'clear start)')


def crowd_scenarios(pedestrians, n, seed, source='', protocol=CROWD_PROTOCOL, stats=None):
    """Draw the first n crowd windows for this seed (a prefix of a longer set)."""
    rng = np.random.default_rng(seed)
    return [crowd_window(pedestrians, rng, i, source, protocol, stats) for i in range(n)]


def _count(stats, reason):
    if stats is not None:
        stats[reason] = stats.get(reason, 0) + 1
