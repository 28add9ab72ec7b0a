"""The steady-clock watchdog's own thread: it fires while the thread that feeds it is blocked."""
import time

from friwalk_socnav.ros.watchdog import SteadyWatchdog


def test_fires_while_the_feeding_thread_hangs_and_stops_once_fed():
    fired = []
    dog = SteadyWatchdog(0.01, lambda: 0.1, lambda age: fired.append((time.monotonic(), age)))
    dog.start()
    try:
        dog.feed()
        hang_start = time.monotonic()
        time.sleep(1.0)          # a hung callback: nothing feeds the watchdog for 1 s
        hang_end = time.monotonic()
        during = [(t, age) for t, age in fired if t < hang_end]
        assert during, 'the watchdog never fired while the feeding thread hung'
        assert all(age > 0.1 for _t, age in during)
        assert during[0][0] >= hang_start + 0.1     # not before the timeout ran out
        dog.feed()               # commands decided again: a check now does not fire
        assert not dog.check()
    finally:
        dog.stop()
    assert not dog._thread.is_alive()
