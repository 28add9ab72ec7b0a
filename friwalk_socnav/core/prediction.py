"""
How wrong the constant-velocity prediction of each human has been (no ROS, plain Python).

The clearance guard (core/guard.py) predicts every human walking on at its measured velocity.
That is exact for a pedestrian who keeps its course and wrong for one whose heading wanders.
For each human, at every new measurement (stamp t [s], position p [m], velocity v [m/s]), the
tracker compares where the human is with where the constant-velocity prediction made from the
latest sample at least `lag` seconds older (stamp t0) put it:

    e(t) = | p(t) - p(t0) - v(t0) (t - t0) |                              [m]

and keeps the human's error rate: the largest e over the last `window` seconds, per second of
prediction,

    r = max_{t - window <= s <= t} e(s) / (s - t0(s))                     [m/s]

The guard widens its clearance to that human by min(g r t, cap) at prediction time t: a cone
around the prediction, zero for a human who walks straight (for whom the guard acts exactly as
without it) and growing for one just seen to turn. A sample whose velocity is exactly zero does
not start a prediction (a tracker reports 0 until it has two positions), a repeated stamp
changes nothing, and a stamp older than the last restarts that human's history. So the stamps
must advance: states that all carry stamp 0 never age, and the widening then stays off (the
navground behaviour stamps its states with its own clock for this reason).
"""
from collections import deque
import math


class _Track:
    """One human's samples (t, x, y, vx, vy) of the last lag and its errors of the last window."""

    def __init__(self):
        self.samples = deque()
        self.rates = deque()        # (t, r), r decreasing from the front (a sliding maximum)

    def rate(self):
        return self.rates[0][1] if self.rates else 0.0


class PredictionError:
    """
    Per-human error rate [m/s] of the constant-velocity prediction (see the module).

    lag [s]: how far back the checked prediction starts; window [s]: how long an error is
    remembered. update() is called once per control step with the humans of that step.
    """

    def __init__(self, lag=2.0, window=3.0):
        if not (lag > 0.0 and window >= 0.0):
            raise ValueError(f'prediction error: lag {lag} s must be > 0 and window '
                             f'{window} s >= 0')
        self.lag = float(lag)
        self.window = float(window)
        self.tracks = {}

    def reset(self):
        self.tracks = {}

    def update(self, keys, humans):
        """
        Add this step's measurements and return each human's error rate r [m/s] (a list).

        keys: one hashable id per human (as the controller's ids); humans: BodyStates with
        x, y [m], vx, vy [m/s] and stamp [s]. A human absent from this step is forgotten.
        """
        tracks = {}
        out = []
        for key, h in zip(keys, humans):
            track = self.tracks.get(key)
            if track is None or (track.samples and h.stamp < track.samples[-1][0]):
                track = _Track()
            tracks[key] = track
            if not track.samples or h.stamp > track.samples[-1][0]:
                self._add(track, h)
            out.append(track.rate())
        self.tracks = tracks
        return out

    def _add(self, track, h):
        t = h.stamp
        samples = track.samples
        samples.append((t, h.x, h.y, h.vx, h.vy))
        while len(samples) > 1 and t - samples[1][0] >= self.lag:
            samples.popleft()       # the front stays the latest sample at least lag old
        t0, x0, y0, vx0, vy0 = samples[0]
        elapsed = t - t0
        rates = track.rates
        if elapsed >= self.lag and (vx0, vy0) != (0.0, 0.0):
            r = math.hypot(h.x - x0 - vx0 * elapsed, h.y - y0 - vy0 * elapsed) / elapsed
            while rates and rates[-1][1] <= r:
                rates.pop()
            rates.append((t, r))
        while rates and t - rates[0][0] > self.window:
            rates.popleft()
