"""Every command carries the reason of the stage that decided it (Internals.reason)."""
from collections import Counter

from friwalk_socnav.core.controller import ProposedController
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import paper_scenarios
from friwalk_socnav.core.simulation import simulate
from friwalk_socnav.core.types import BodyState
import pytest

REASONS = {'field', 'side:opinion', 'side:rule', 'filter:slow', 'filter:stop', 'filter:swerve'}


def reasons(name, values, monkeypatch):
    """Return the Counter of reasons over the ticks of a lab scenario."""
    seen = Counter()
    step = ProposedController.step

    def counted(self, *args, **kwargs):
        command, internals = step(self, *args, **kwargs)
        seen[internals.reason] += 1
        return command, internals

    monkeypatch.setattr(ProposedController, 'step', counted)
    simulate(paper_scenarios()[name], Params().with_values(values))
    return seen


@pytest.mark.parametrize('safety', ['legacy', 'filter'])
def test_the_opinion_sets_the_side_of_a_head_on_human(safety, monkeypatch):
    seen = reasons('head_on', {'safety': safety}, monkeypatch)
    assert set(seen) <= REASONS
    assert seen['side:opinion'] > 0 and seen['side:rule'] == 0
    assert seen['field'] > 0            # before and after the encounter: the field alone


@pytest.mark.parametrize('safety', ['legacy', 'filter'])
def test_a_crossing_human_is_let_through_by_speed(safety, monkeypatch):
    seen = reasons('crossing', {'safety': safety}, monkeypatch)
    assert seen['filter:slow'] + seen['filter:stop'] > 0
    assert seen['filter:swerve'] == 0 and seen['side:opinion'] == 0


@pytest.mark.parametrize('safety', ['legacy', 'filter'])
def test_the_side_rule_sets_the_side_of_humans_the_opinion_is_not_about(safety, monkeypatch):
    seen = reasons('several_humans', {'safety': safety}, monkeypatch)
    assert set(seen) <= REASONS and seen['side:rule'] > 0


def test_an_empty_scene_is_the_field_alone():
    ctrl = ProposedController(Params())
    _, internals = ctrl.step(BodyState(0.0, 0.0, 0.0), [], (5.0, 0.0), 0.02)
    assert internals.reason == 'field' and not internals.guarded
