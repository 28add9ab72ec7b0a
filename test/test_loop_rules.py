"""The planner loop's rules one by one, with the reason each tick gives (no ROS)."""
import math

from friwalk_socnav.core.params import Params
from friwalk_socnav.core.types import Command
from friwalk_socnav.loop.params import NodeParams, PHYSICAL_CAPS
from friwalk_socnav.loop.planner_loop import clip_to_caps, PlannerLoop
import pytest

Q = (0.0, 0.0, 0.0, 1.0)


def _driving(**node):
    loop = PlannerLoop(Params(), NodeParams(**node))
    loop.set_goal((5.0, 0.0))
    loop.robot_pose(0.0, 0.0, 'world', (0.0, 0.0, 0.0), Q)
    return loop


def test_drives_with_a_fresh_pose_a_goal_and_a_human_source():
    tick = _driving().tick(0.01)
    assert tick.reason == 'ok' and tick.command.v > 0.0


def test_no_human_source_refuses_to_drive_and_says_why():
    tick = _driving(discover_humans=False).tick(0.01)
    assert tick.reason == 'no_human_source' and tick.command.v == 0.0
    assert 'discover_humans' in tick.detail


@pytest.mark.parametrize('where', [(0.0, 0.0), (0.3, 0.1), (0.49, 0.0)])
def test_a_human_in_the_stop_zone_stops_the_walker(where):
    loop = _driving()
    loop.human_pose('h', 0.0, 0.0, 'world', (*where, 0.0), Q)
    tick = loop.tick(0.01)
    assert tick.reason == 'human_too_close' and tick.command.v == 0.0
    assert tick.command.omega == 0.0 and tick.stepped


def test_a_human_behind_or_beyond_the_stop_distance_does_not_stop_it():
    loop = _driving()
    loop.human_pose('behind', 0.0, 0.0, 'world', (-0.3, 0.0, 0.0), Q)
    loop.human_pose('far', 0.0, 0.0, 'world', (0.0, 3.0, 0.0), Q)
    assert loop.tick(0.01).reason == 'ok'


def test_stale_and_far_clocks_name_use_sim_time():
    loop = _driving()
    assert loop.tick(0.25).reason == 'robot_stale'
    loop = _driving()
    tick = loop.tick(1.8e9)        # a wall clock fed simulated stamps
    assert tick.reason == 'robot_stale' and 'use_sim_time' in tick.detail
    assert 'use_sim_time' not in _driving().tick(0.25).detail


def test_commands_are_clipped_to_the_physical_caps():
    big = clip_to_caps(Command(100.0, -100.0, 3.0))
    assert big == (PHYSICAL_CAPS['v_max'], -PHYSICAL_CAPS['omega_max'],
                   PHYSICAL_CAPS['steering_max'])
    assert clip_to_caps(Command(0.2, 0.1, 0.0)) == (0.2, 0.1, 0.0)


def test_clock_going_back_forgets_the_poses():
    loop = _driving()
    assert loop.tick(0.05).reason == 'ok'
    assert loop.tick(0.01).reason == 'no_robot_pose' and loop.clock_resets == 1


def test_undecodable_messages_are_counted_per_body():
    loop = _driving()
    loop.undecodable('robot')
    loop.undecodable('robot')
    assert loop.skipped()['robot']['undecodable'] == 2
    assert math.isfinite(loop.tick(0.01).command.v)
