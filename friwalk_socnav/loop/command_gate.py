"""
Which decided commands the planner sends: nav2's habit, or a heartbeat.

nav2's controller server publishes while it drives a goal and one zero when it stops, so
teleop or another controller can have the base the rest of the time. The planner does the
same: while a goal is active (set and not reached) every tick's command goes out, zeros
included (a person in the way, a stale or missing pose: the base gets zeros at the rate);
when the goal ends (reached, cancelled, refused) exactly one zero goes out, then nothing.
`command_heartbeat` keeps the old continuous stream (zeros at the rate without a goal) for
bases that stop without one. Fail-safes outside the ticks (watchdog, signals, a fault, a
second robot publisher) publish their zero whatever the gate says. No rclpy.
"""

SEND = 'send'
"""Send the tick's command."""
FINAL = 'final'
"""Send one zero command: the goal just ended."""
QUIET = 'quiet'
"""Send nothing: no goal is active and its last zero is out."""


class CommandGate:
    """Decides per tick whether its command goes out; remembers whether a stream is open."""

    def __init__(self, heartbeat: bool = False):
        """`heartbeat`: send every tick's command, goal or not (the old stream)."""
        self.heartbeat = heartbeat
        self.streaming = False

    def goal_set(self) -> None:
        """Note a new goal: its end owes a zero, even when it is reached at once."""
        self.streaming = True

    def zero_sent(self) -> None:
        """Note a zero sent outside the ticks (a cancel): the stream is closed."""
        self.streaming = False

    def decide(self, active: bool) -> str:
        """Return SEND, FINAL or QUIET for a tick; `active`: a goal is set and not reached."""
        if active:
            self.streaming = True
            return SEND
        was, self.streaming = self.streaming, False
        if self.heartbeat:
            return SEND
        return FINAL if was else QUIET
