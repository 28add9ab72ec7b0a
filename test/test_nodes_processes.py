"""The nodes as separate processes from the installed executables, talking over DDS."""
import json
import math
import os
from pathlib import Path
import signal
import subprocess
import time

from friwalk_socnav import scenario_files
from friwalk_socnav.cli.demo import node_command
from friwalk_socnav.ros import topics
from geometry_msgs.msg import PoseStamped, TwistStamped
import pytest
from test_nodes_support import is_zero, new_domain, pose, probe_node, RosContext

REPO = Path(__file__).resolve().parent.parent


def _env(domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONUNBUFFERED='1')
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO), env.get('PYTHONPATH')) if p)
    return env


def _start(name, domain, *ros_args):
    return subprocess.Popen(node_command(name) + ['--ros-args', *ros_args], env=_env(domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _stop(proc, sig=signal.SIGINT, timeout=10):
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f'process did not stop on {sig!r}:\n{err}')
    return proc.returncode, out + err


@pytest.mark.parametrize('name', ['head_on', pytest.param('crossing', marks=pytest.mark.slow)])
def test_simulator_and_planner_processes_reach_goal(name, tmp_path):
    domain = new_domain()
    sf = scenario_files.load(name)
    metrics_file = tmp_path / 'metrics.json'
    planner = _start('planner', domain, '-p', 'use_sim_time:=true',
                     '-p', f"human_bodies:=[{','.join(sf.human_bodies)}]")
    sim = _start('simulator', domain, '-p', f'scenario:={name}', '-p', 'real_time_factor:=4.0',
                 '-p', 'exit_on_done:=true', '-p', f'metrics_file:={metrics_file}')
    try:
        out, err = sim.communicate(timeout=60)
        sim_rc, sim_log = sim.returncode, out + err
    finally:
        rc, log = _stop(planner)
    assert sim_rc == 0, sim_log
    assert rc == 0, log
    result = json.loads(metrics_file.read_text())
    m = result['metrics']
    assert result['done'] == 'goal reached', (result['done'], sim_log, log)
    assert m['reached_goal'] and not m['collision']
    assert math.isfinite(m['min_distance']) and m['min_distance'] > 0.4
    assert 'reached: stopping' in log
    assert 'published a zero command' in log


def _robot_probe(ros):
    """Return a probe node publishing robot poses and the cmd_vel messages it receives."""
    probe = ros.add(probe_node(ros.context))
    pub = probe.create_publisher(PoseStamped, topics.mocap_topic(topics.ROBOT_BODY),
                                 topics.sensor_qos())
    cmds = []
    probe.create_subscription(TwistStamped, topics.CMD_VEL, cmds.append, topics.reliable_qos())
    return probe, pub, cmds


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM] + [
    pytest.param(s, marks=pytest.mark.slow) for s in (
        signal.SIGHUP, signal.SIGQUIT, signal.SIGUSR1, signal.SIGUSR2, signal.SIGPIPE)],
    ids=lambda s: signal.Signals(s).name)
def test_signal_leaves_zero_command_last(sig):
    """Every catchable stop signal to a driving planner: a zero command last, then it exits."""
    with RosContext() as ros:
        planner = _start('planner', ros.domain, '-p', 'goal_x:=5.0', '-p', 'goal_y:=0.0')
        try:
            probe, pub, cmds = _robot_probe(ros)

            def feed(seconds, until=lambda: False):
                end = time.monotonic() + seconds
                while time.monotonic() < end and not until():
                    t = probe.get_clock().now().nanoseconds * 1e-9
                    pub.publish(pose(0.0, 0.0, 0.0, t))
                    ros.spin_for(0.01)
            feed(15.0, until=lambda: sum(not is_zero(c.twist) for c in cmds) >= 10)
            assert sum(not is_zero(c.twist) for c in cmds) >= 10, 'planner never drove'
            planner.send_signal(sig)
            feed(5.0, until=lambda: planner.poll() is not None)
            ros.spin_for(0.3)
        finally:
            rc, log = _stop(planner)
    assert rc == (0 if sig in (signal.SIGINT, signal.SIGTERM) else 128 + sig), log
    assert is_zero(cmds[-1].twist), cmds[-1]
    assert 'published a zero command' in log
    assert f'{signal.Signals(sig).name} received' in log
    assert 'Traceback' not in log


@pytest.mark.parametrize('name, args, named', [
    ('planner', ['-p', 'human_timeout:=abc'], "'human_timeout' = 'abc'"),
    ('planner', ['-p', 'v_max:=100.0'], 'physical limit'),
    ('planner', ['-p', "discover_humans:='false'"], "'discover_humans'"),
    ('planner', ['-p', 'executor:=bogus'], "'executor'"),
    ('planner', ['-p', 'humann_timeout:=1.0'], "did you mean 'human_timeout'"),
    ('simulator', ['-p', 'publish_clock:=1'], "'publish_clock'"),
    ('simulator', ['-p', 'scenari:=head_on'], "did you mean 'scenario'"),
])
def test_bad_parameter_at_start_is_one_line_and_exit_2(name, args, named):
    """Refused before anything is published: nothing on cmd_vel, one line, status 2."""
    with RosContext() as ros:
        probe = ros.add(probe_node(ros.context))
        cmds = []
        probe.create_subscription(TwistStamped, topics.CMD_VEL, cmds.append,
                                  topics.reliable_qos())
        proc = _start(name, ros.domain, *args)
        ros.spin_until(lambda: proc.poll() is not None, 20.0)
        out, err = proc.communicate(timeout=10)
        ros.spin_for(0.2)
    assert proc.returncode == 2, out + err
    lines = [line for line in (out + err).splitlines() if line.strip()]
    assert len(lines) == 1 and named in lines[0] and lines[0].startswith('error: '), lines
    assert cmds == []


@pytest.mark.parametrize('name', ['planner', 'simulator'])
def test_help_prints_usage_without_starting_a_node(name):
    proc = subprocess.run(node_command(name) + ['--help'], env=_env(new_domain()),
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f'usage: {name}')
    assert ('human_timeout' if name == 'planner' else 'real_time_factor') in proc.stdout
    assert '[INFO]' not in proc.stdout + proc.stderr     # no node, no log line


def _drive(ros, probe, pub, cmds, until, seconds=15.0, data=None):
    """Publish robot poses at the origin (plus raw `data` once) until `until()`."""
    end = time.monotonic() + seconds
    while time.monotonic() < end and not until():
        if data is not None:
            pub.publish(data)
            data = None
        t = probe.get_clock().now().nanoseconds * 1e-9
        pub.publish(pose(0.0, 0.0, 0.0, t))
        ros.spin_for(0.01)
    return until()


def test_malformed_robot_pose_is_dropped_and_the_planner_drives_on():
    """The issue's bytes (00 01 00 00 + eight ff) on the robot topic: counted, not fatal."""
    bad = bytes([0, 1, 0, 0]) + b'\xff' * 8
    with RosContext() as ros:
        planner = _start('planner', ros.domain, '-p', 'goal_x:=5.0', '-p', 'goal_y:=0.0')
        try:
            probe, pub, cmds = _robot_probe(ros)
            assert _drive(ros, probe, pub, cmds, lambda: sum(
                not is_zero(c.twist) for c in cmds) >= 5), 'planner never drove'
            n = len(cmds)
            for _ in range(20):
                pub.publish(bad)
                ros.spin_for(0.005)
            assert _drive(ros, probe, pub, cmds, lambda: sum(
                not is_zero(c.twist) for c in cmds[n:]) >= 20), 'planner stopped driving'
            assert planner.poll() is None, 'the planner died on a malformed message'
        finally:
            rc, log = _stop(planner)
    assert rc == 0, log
    assert 'dropping a message' in log and 'Traceback' not in log


INJECTED = """
import sys
from friwalk_socnav.loop.planner_loop import PlannerLoop
from friwalk_socnav.ros import planner_node
tick, ok = PlannerLoop.tick, []
def faulty(self, now, opinions=None):
    result = tick(self, now, opinions)
    ok.append(result.reason == 'ok')
    if sum(ok) > 20:
        raise RuntimeError('injected fault')
    return result
PlannerLoop.tick = faulty
planner_node.main()
"""


def test_exception_in_a_callback_publishes_zero_then_exits_1():
    import sys
    with RosContext() as ros:
        proc = subprocess.Popen([sys.executable, '-c', INJECTED, '--ros-args', '-p',
                                 'goal_x:=5.0', '-p', 'goal_y:=0.0'], env=_env(ros.domain),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            probe, pub, cmds = _robot_probe(ros)
            _drive(ros, probe, pub, cmds, lambda: proc.poll() is not None, seconds=20.0)
            ros.spin_for(0.3)
        finally:
            rc, log = _stop(proc)
    assert rc == 1, log
    assert 'injected fault' in log and 'published a zero' in log
    assert any(not is_zero(c.twist) for c in cmds), 'it never drove before the fault'
    assert is_zero(cmds[-1].twist), cmds[-1]


STANDING = """name: standing_on_path
description: 'A human stands still on the straight path to the goal.'
duration: 20.0
robot:
  body: friwalk
  start: [-2.5, 0.0, 0.0]
  goal: [2.5, 0.0]
humans:
- body: visitor
  model: unaware
  start: [0.0, 0.0]
  goal: [0.0, 0.0]
  speed: 0.0
"""


@pytest.mark.slow
def test_shipped_config_avoids_a_human_standing_on_the_path(tmp_path):
    """config/planner.yaml as shipped: discovery finds 'visitor', listed nowhere."""
    scenario = tmp_path / 'standing.yaml'
    scenario.write_text(STANDING)
    metrics_file = tmp_path / 'metrics.json'
    domain = new_domain()
    planner = _start('planner', domain, '--params-file', str(REPO / 'config' / 'planner.yaml'),
                     '-p', 'use_sim_time:=true')
    sim = _start('simulator', domain, '-p', f'scenario:={scenario}',
                 '-p', 'real_time_factor:=4.0', '-p', 'exit_on_done:=true',
                 '-p', f'metrics_file:={metrics_file}')
    try:
        out, err = sim.communicate(timeout=90)
        sim_log = out + err
    finally:
        rc, log = _stop(planner)
    assert sim.returncode == 0, sim_log
    assert rc == 0, log
    assert "discovered human 'visitor'" in log
    m = json.loads(metrics_file.read_text())['metrics']
    # the point here is the human source: the method itself may circle a standing human
    # (path 10 m, goal not reached in 40 s with the current defaults)
    assert not m['collision'] and m['min_distance'] > 0.5, (m, log)


def test_unknown_scenario_exits_2_with_message():
    proc = _start('simulator', new_domain(), '-p', 'scenario:=no_such_scenario')
    out, err = proc.communicate(timeout=20)
    rc, log = proc.returncode, out + err
    assert rc == 2
    assert "scenario 'no_such_scenario' not found" in log
    assert 'Traceback' not in log


def test_colcon_installed_planner_starts(colcon_install):
    domain = new_domain()
    env = dict(colcon_install.env, ROS_DOMAIN_ID=str(domain),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    share = colcon_install.share_dir
    assert (share / 'config' / 'scenarios' / 'head_on.yaml').is_file()
    with RosContext(domain) as ros:
        proc = colcon_install.popen('planner', '--ros-args', '--params-file',
                                    str(share / 'config' / 'planner.yaml'),
                                    '-p', 'goal_x:=1.0', '-p', 'goal_y:=0.0', env=env)
        try:
            probe = ros.add(probe_node(ros.context))
            cmds = []
            probe.create_subscription(TwistStamped, topics.CMD_VEL, cmds.append,
                                      topics.reliable_qos())
            ros.spin_until(lambda: len(cmds) >= 5 or proc.poll() is not None, 20.0)
        finally:
            rc, log = _stop(proc)
    assert len(cmds) >= 5, log
    assert all(is_zero(c.twist) for c in cmds)      # no robot pose: standstill
    assert rc == 0, log
    assert "planner: method 'proposed'" in log
    assert 'no valid robot pose' in log


@pytest.mark.slow
def test_latency_benchmark_measures_planner_process():
    from friwalk_socnav.ros import latency_benchmark
    r = latency_benchmark._one_run('pose', 50.0, 2, 60.0, 1.5, 0.5, new_domain())
    # the robot pose comes at 50 Hz and each one triggers a step
    assert 0.5 * 50 * 1.5 <= r['commands_received'] <= 1.5 * 50 * 1.5
    assert 0.0 < r['pose_to_cmd_ms_median'] <= r['pose_to_cmd_ms_p99']
    assert 0.0 < r['dds_round_trip_ms_median'] <= r['dds_round_trip_ms_p99']
    assert 0.0 < r['cpu_share_of_one_core'] < 2.0
