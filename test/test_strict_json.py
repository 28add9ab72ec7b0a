"""Every JSON the package writes is strict: null for a missing number, never a bare NaN."""
import json
import math

from friwalk_socnav import jsonio
from friwalk_socnav.ros.simulator_node import SimulatorNode
import numpy as np
import pytest
from rclpy.parameter import Parameter
from test_nodes_support import RosContext


def _strict(text):
    """Parse `text` as JSON, refusing NaN and Infinity (what jq and browsers do)."""
    def refuse(name):
        raise ValueError(f'not JSON: {name}')
    return json.loads(text, parse_constant=refuse)


def test_non_finite_numbers_become_null_and_numpy_scalars_plain():
    doc = {'a': math.nan, 'b': [1.0, -math.inf, np.float64(2.5), np.int64(3)],
           'c': (np.bool_(True), 'x'), 4: {'d': np.float32('nan')}}
    assert _strict(jsonio.dumps(doc)) == {'a': None, 'b': [1.0, None, 2.5, 3],
                                          'c': [True, 'x'], '4': {'d': None}}
    with pytest.raises(ValueError):
        _strict(json.dumps({'a': math.nan}))


def test_simulator_metrics_file_and_topic_are_strict(tmp_path):
    """A run cut at once: no planner internals, NaN everywhere Python would write NaN."""
    path = tmp_path / 'metrics.json'
    with RosContext() as ros:
        sim = ros.add(SimulatorNode(context=ros.context, parameter_overrides=[
            Parameter('metrics_file', value=str(path)),
            Parameter('wait_for_planner', value=False)]))
        sim._finish('time limit')
        published = sim.pub_metrics
        text = path.read_text()
        assert published is not None
    doc = _strict(text)
    assert doc['done'] == 'time limit'
    assert doc['trajectory']['planner_z_u_inside'][0][:2] == [None, None]
    assert 'NaN' not in text
