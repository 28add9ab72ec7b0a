"""
A watchdog on the steady clock: a zero command when no fresh one was decided in time.

The control timer runs on the node clock; with use_sim_time that is /clock, so when /clock
stops (simulator killed or at its time limit, `use_sim_time` on a robot without /clock) the
timer stops with it and the last command would stay on cmd_vel. This watchdog is a thread of
its own on time.monotonic() (steady, immune to /clock and to wall-clock jumps): every
`period` [s] it asks how long ago the node last decided a command (`feed()`), and when that is
more than `timeout()` [s] it calls `on_stale(age_s)`, again at every period while it lasts.
A thread, not an rclpy timer: it also fires while a callback of the single-threaded executor
hangs. Publishing from it is safe (rclpy publishers take their handle's lock).
"""
import sys
import threading
import time


class SteadyWatchdog:
    """Call on_stale(age [s]) every period [s] while no command was fed for timeout() [s]."""

    def __init__(self, period, timeout, on_stale, name='steady-watchdog'):
        """period: check interval [s]; timeout: callable -> [s]; on_stale(age_s)."""
        self.period, self.timeout, self.on_stale = period, timeout, on_stale
        self.last_fed = time.monotonic()
        self.fired = 0                     # times on_stale was called
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self):
        """Start checking (the clock of `feed` starts now)."""
        self.last_fed = time.monotonic()
        self._thread.start()
        return self

    def feed(self):
        """Say that a fresh command was decided just now."""
        self.last_fed = time.monotonic()

    def age(self):
        """Steady time since the last fed command [s]."""
        return time.monotonic() - self.last_fed

    def check(self):
        """One check: call on_stale when the last command is too old; returns whether it did."""
        age = self.age()
        if age <= self.timeout():
            return False
        self.fired += 1
        self.on_stale(age)
        return True

    def _run(self):
        failed = False
        while not self._stop.wait(self.period):
            try:
                self.check()
            except Exception as exc:  # noqa: B902 - keep watching; say so once
                if not failed:
                    print(f'steady watchdog: could not publish the zero command: {exc!r}',
                          file=sys.stderr, flush=True)
                failed = True

    def stop(self, timeout=1.0):
        """Stop the thread and wait for it (at most `timeout` [s])."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout)
