"""
Velocity of a tracked body estimated from its positions, as the planner sees it.

The planner node, replay and the batch simulation all hand the controller velocities estimated
this way from the (mocap) positions, so a simulated run, a live run and its replay see the
same inputs: the tracker gives positions and headings, not velocities.
"""


VELOCITY_TAU = 0.1        # s, low-pass time constant of the estimate
VELOCITY_MAX_GAP = 0.5    # s, the longest gap between two positions that is bridged


class VelocityEstimator:
    """
    World-frame velocity [m/s] of a body from successive positions, low-passed.

    v_k = v_(k-1) + a (dp/dt - v_(k-1)) with a = dt / (tau + dt); the first pair of samples sets
    v directly; a gap longer than max_gap [s] (or time going back) restarts the estimate, with
    velocity 0 until two close samples arrive; a second position at the same time replaces the
    first and keeps the estimate.
    """

    def __init__(self, tau=VELOCITY_TAU, max_gap=VELOCITY_MAX_GAP):
        """Low-pass time constant tau [s] and the longest gap [s] that is bridged."""
        self.tau, self.max_gap = tau, max_gap
        self.reset()

    def reset(self):
        """Forget the history."""
        self.last = None
        self.vx = self.vy = 0.0
        self.valid = False

    def update(self, x, y, t):
        """Add a position (x, y) [m] at time t [s]; returns the filtered (vx, vy) [m/s]."""
        if self.last is not None:
            lx, ly, lt = self.last
            dt = t - lt
            if dt == 0.0:
                # a newer position at the same time (poses taken together, each at the tick's
                # time): it replaces the last one, the estimate stands
                self.last = (x, y, t)
                return self.vx, self.vy
            if dt < 0.0 or dt > self.max_gap:
                self.reset()
            else:
                rx, ry = (x - lx) / dt, (y - ly) / dt
                if self.valid:
                    a = dt / (self.tau + dt)
                    self.vx += a * (rx - self.vx)
                    self.vy += a * (ry - self.vy)
                else:
                    self.vx, self.vy, self.valid = rx, ry, True
        self.last = (x, y, t)
        return self.vx, self.vy


class Perception:
    """
    What the planner sees of a body: its true pose with the velocity estimated from positions.

    One VelocityEstimator per body key; `see(key, state, t)` returns the state with (vx, vy)
    replaced by the estimate at time t [s].
    """

    def __init__(self, tau=VELOCITY_TAU, max_gap=VELOCITY_MAX_GAP):
        """Estimators with low-pass time constant tau [s] and longest bridged gap [s]."""
        self.tau, self.max_gap = tau, max_gap
        self.estimators = {}

    def see(self, key, state, t):
        """Return `state` (BodyState) with the estimated velocity [m/s] of body `key`."""
        est = self.estimators.get(key)
        if est is None:
            est = self.estimators[key] = VelocityEstimator(self.tau, self.max_gap)
        vx, vy = est.update(state.x, state.y, t)
        return state._replace(vx=vx, vy=vy)
