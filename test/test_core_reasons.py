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


def ticks(scenario, values, monkeypatch):
    """Return every Tick of a simulated scenario (the robot's planner loop)."""
    import friwalk_socnav.loop.planner_loop as pl
    out = []
    tick = pl.PlannerLoop.tick

    def kept(self, *args, **kwargs):
        t = tick(self, *args, **kwargs)
        out.append(t)
        return t

    monkeypatch.setattr(pl.PlannerLoop, 'tick', kept)
    simulate(scenario, Params().with_values(values))
    return out


def test_each_command_says_what_its_stage_acted_on(monkeypatch):
    # head-on: the opinion sets the side of the only human, the walker keeping them on its
    # right (it swings left, gamma -1); the conflict test lets them through by speed first
    seen = ticks(paper_scenarios()['head_on'], {}, monkeypatch)
    side = [t for t in seen if t.decided_by == 'side:opinion']
    assert side and all(t.internals.cause == (0, -1) for t in side)
    assert "passes 'human1' keeping them on its right: set by the opinion" in side[0].why()
    slow = [t for t in seen if t.decided_by == 'filter:slow']
    assert slow and all(t.internals.cause[0] == 'yield' and t.internals.cause[2] == (0,)
                        and 0.0 < t.internals.cause[1] < Params().controller.v_max
                        for t in slow)
    assert "lets 'human1' through on its goal line: at most" in slow[0].why()
    field = [t for t in seen if t.decided_by == 'field']
    assert field and all(t.internals.cause == () for t in field)
    held = [t for t in seen if t.reason != 'ok']
    assert held and all(t.why() == t.detail for t in held)      # the loop's own detail


def test_the_last_stage_says_the_clearance_its_command_keeps(monkeypatch):
    seen = ticks(paper_scenarios()['several_humans'], {}, monkeypatch)
    guard = [t for t in seen if t.decided_by in ('filter:swerve', 'filter:stop')]
    assert guard and all(t.internals.cause[0] == 'guard' and t.internals.cause[1] >= 0.0
                         for t in guard)
    assert 'the clearance guard' in guard[0].why() and 'keeps' in guard[0].why()
    rule = [t for t in seen if t.decided_by == 'side:rule']
    assert rule and 'set by the side rule' in rule[0].why()


def test_a_cause_names_the_human_of_the_input_not_of_the_scene(monkeypatch):
    # a far standing person first in the list is out of every stage's reach: the scene drops
    # it, and the side's human must still be named by its place in the input (human2)
    from dataclasses import replace
    head_on = paper_scenarios()['head_on']
    far = {'model': 'unaware', 'start': [60.0, 60.0], 'goal': [60.0, 60.0], 'speed': 0.0}
    seen = ticks(replace(head_on, humans=[far] + list(head_on.humans)), {}, monkeypatch)
    side = [t for t in seen if t.decided_by == 'side:opinion']
    assert side and all(t.internals.cause[0] == 1 for t in side)
    assert "'human2'" in side[0].why()


@pytest.mark.parametrize('method, by', [('opinion', 'set by the opinion'),
                                        ('ovals', "set by Boldrer's side rule")])
def test_the_baselines_say_who_sets_their_side(method, by, monkeypatch):
    # on the robot a baseline can drive too (method: opinion / ovals): its why must be its own
    seen = ticks(paper_scenarios()['head_on'], {'method': method}, monkeypatch)
    side = [t for t in seen if t.decided_by.startswith('side:')]
    assert side and all(t.internals.cause[:2] == (0, t.internals.gamma) for t in side)
    assert by in side[0].why() and "'human1'" in side[0].why()
    field = [t for t in seen if t.decided_by == 'field']
    assert field and all(t.internals.cause == () for t in field)
