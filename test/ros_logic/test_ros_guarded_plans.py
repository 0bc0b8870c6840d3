"""The plan service's guard (plan_mode "guarded"): the DAgger loop's line search per request.

A model with a lambda path (positives: reaches with a 10 cm bump; one negative: the bump pushed
down), stored contacts under the bump (the obstacle below the path, normals -z): the guarded
plan is the line search's choice (``guard_line_search``, the same function the core loop
calls), it clears the linearised contacts better than the lambda = 0 plan, it stays within the
shape bound or says that the bound limited it, and a contact far from the request changes
nothing. ``fixed`` keeps the old behaviour.
"""
import json

import numpy as np
import pytest
from ros_helpers import GOAL, START, demo

from pndmp_core.dagger import (StoredContacts, TargetLoopSettings, constraints_for_plan,
                               guard_line_search, search_grid)
from pndmp_core.pndmp import PNDMP
from pndmp_ros._logic import TrajectoryServerCore


@pytest.fixture(scope="module")
def model():
    positives = [demo(k) for k in range(4)]
    t, p = demo(1)
    negative = (t, p - np.outer(np.sin(np.pi * t / t[-1]), [0.0, 0.0, 0.03]))
    return PNDMP(n_components=4, negative_weight=0.5, random_state=0, n_path_steps=1,
                 trust_region=None).fit(positives, [negative])


def _contacts(model, offset=(0.0, 0.0, 0.0), depth=0.004):
    p0 = model.generate(START, GOAL, negative_weight=0.0).position
    mid = p0[len(p0) // 3] + np.asarray(offset)
    return StoredContacts([mid], [[0.0, 0.0, -1.0]], [depth], margin=0.003)


def _server(model, contacts=None, **kw):
    server = TrajectoryServerCore(None, negative_weight=0.5, plan_mode="guarded", **kw)
    server.set_model(model)
    if contacts is not None:
        server.set_constraints_json(json.dumps(dict(contacts.to_json(), retrain=1)))
    return server


def test_without_stored_contacts_a_guarded_plan_is_the_lambda_0_plan(model):
    result = _server(model).plan(START, GOAL)
    assert result.ok and "guarded: no stored contact" in result.message
    np.testing.assert_allclose(result.positions,
                               model.generate(START, GOAL, negative_weight=0.0).position)


def test_a_contact_far_from_the_request_changes_nothing(model):
    far = _contacts(model, offset=(0.0, 0.0, 0.5))
    result = _server(model, far).plan(START, GOAL)
    assert "no stored contact near this plan" in result.message
    np.testing.assert_allclose(result.positions,
                               model.generate(START, GOAL, negative_weight=0.0).position)


def test_near_contacts_get_the_loops_line_search(model):
    contacts = _contacts(model)
    server = _server(model, contacts)
    result = server.plan(START, GOAL)
    assert result.ok and "guarded: 1 contacts near" in result.message, result.message
    # the same choice as the core loop's guard on the same constraints
    first = model.generate(START, GOAL, negative_weight=0.0)
    p0 = first.position[:first.end_index + 1]
    constraints = constraints_for_plan(p0, contacts, radius=0.05,
                                       need_factor=TargetLoopSettings().need_factor)
    step = guard_line_search(model, START, GOAL, constraints, TargetLoopSettings(), p0=p0)
    assert step.negative_weight > 0 and f"negative_weight {step.negative_weight:g} " in \
        result.message
    np.testing.assert_allclose(result.positions, step.trajectory.position)
    # it moves the plan up, away from the obstacle: more slack than lambda = 0
    n = len(p0)
    assert constraints.slack(result.positions[:n])[0] >= constraints.slack(p0)[0]
    record = step.record
    assert record.shape_to_p0 <= record.bound * (1 + 1e-9) or record.limited_by


def test_a_new_model_is_searched_again_not_remembered(model):
    """The remembered choice belongs to a model version, not to an object: a model refitted
    in place and installed again (or a new one that takes a freed model's id) gets its own
    search."""
    contacts = _contacts(model)
    server = _server(model, contacts)
    first = server.plan(START, GOAL)
    assert "guarded: " in first.message and "(remembered)" in server.plan(START, GOAL).message
    server.set_model(model)                   # the same object, a new version
    again = server.plan(START, GOAL)
    assert "guarded: " in again.message and "(remembered)" not in again.message
    np.testing.assert_array_equal(again.positions, first.positions)


def test_a_guarded_server_fills_the_grid_forcing_when_a_model_arrives(model, caplog):
    """``set_model`` computes the guard's grid forcing ahead (the first plan after a retrain
    then costs its rollouts only); the plans are the ones computed on first use, to the bit."""
    contacts = _contacts(model)
    cold = PNDMP.from_dict(model.to_dict())
    reference = cold.generate_positions(START, GOAL, search_grid(cold, TargetLoopSettings()))
    warm = PNDMP.from_dict(model.to_dict())
    with caplog.at_level("INFO"):
        server = _server(warm, contacts)
    assert "grid forcings in" in caplog.text
    np.testing.assert_array_equal(
        warm.generate_positions(START, GOAL, search_grid(warm, TargetLoopSettings())),
        reference)
    guarded = server.plan(START, GOAL)
    # the same request to a server that installed the model without computing ahead
    cold_server = TrajectoryServerCore(None, negative_weight=0.5, plan_mode="fixed")
    cold_server.set_model(PNDMP.from_dict(model.to_dict()))
    cold_server.set_constraints_json(json.dumps(dict(contacts.to_json(), retrain=1)))
    cold_server.plan_mode = "guarded"
    on_first_use = cold_server.plan(START, GOAL)
    assert guarded.message == on_first_use.message
    np.testing.assert_array_equal(guarded.positions, on_first_use.positions)
    # a fixed-mode server computes nothing ahead
    caplog.clear()
    with caplog.at_level("INFO"):
        TrajectoryServerCore(None, plan_mode="fixed").set_model(PNDMP.from_dict(model.to_dict()))
    assert "grid forcings" not in caplog.text


def test_fixed_mode_plans_at_negative_weight(model):
    server = TrajectoryServerCore(None, negative_weight=0.5, plan_mode="fixed")
    server.set_model(model)
    server.set_constraints_json(json.dumps(_contacts(model).to_json()))
    result = server.plan(START, GOAL)
    np.testing.assert_allclose(result.positions,
                               model.generate(START, GOAL, negative_weight=0.5).position)


def test_bad_plan_mode_and_bad_constraints(model, caplog):
    with pytest.raises(ValueError, match="plan_mode must be 'fixed' or 'guarded'"):
        TrajectoryServerCore(None, plan_mode="smart")
    server = _server(model, _contacts(model))

    class Msg:
        data = json.dumps({"tips": [[0, 0, 0]]})
    with caplog.at_level("ERROR"):
        assert server.on_constraints(Msg) is None
    assert "constraints refused, the old ones kept" in caplog.text
    assert len(server.contacts) == 1


def test_the_collector_publishes_its_negative_contacts_before_each_model(
        store, factory, tmp_path):
    from pndmp_ros._logic import DemoCollectorCore

    published = []
    collector = DemoCollectorCore(store, model_path=tmp_path / "model.json", factory=factory,
                                  publish=lambda name, msg: published.append((name, msg)))
    t, p = demo(0)
    store.add(p, t, frame_id="world", source="rollout", label="negative",
              contacts=[{"point": p[10] + [0, 0, -0.01], "normal": [0.0, 0.0, -1.0],
                         "depth": 0.004, "index": 10}])
    store.add(p, t, frame_id="world", source="operator", label="positive")
    collector._emit_model("{}")
    assert [name for name, _ in published] == ["constraints", "model"]
    data = json.loads(published[0][1].data)
    contacts = StoredContacts.from_json(data)
    np.testing.assert_allclose(contacts.tips, [p[10]])     # the tip at the contact
    assert contacts.depths.tolist() == [0.004] and contacts.margin == collector.target_margin
    assert data["retrain"] == 1
    collector.shutdown()
