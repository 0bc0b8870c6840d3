"""Tests of the trajectory server's plain class (no ROS)."""
import json
import threading

import numpy as np
import pytest
from ros_helpers import GOAL, START, cdr_round_trip, demo, plan_request

from pndmp_core.pndmp import PNDMP
from pndmp_ros import conversions as cv
from pndmp_ros._logic import TrajectoryServerCore


@pytest.fixture(scope="module")
def model():
    return PNDMP(n_components=3, negative_weight=0.3, random_state=0).fit(
        [demo(k) for k in range(3)])


@pytest.fixture
def server(factory):
    return TrajectoryServerCore(factory, frame_id="world", negative_weight=0.0)


def test_plan_before_any_model_is_empty_with_reason(server, factory, caplog):
    res = server.plan(START, GOAL)
    assert not res.ok and "no model yet" in res.message
    with caplog.at_level("WARNING"):
        resp = server.handle_plan(plan_request(factory, START, GOAL), now=5.0)
    assert len(resp.plan.poses) == 0
    assert "no model yet" in caplog.text


def test_plan_matches_the_model_and_stamps_are_request_time_plus_t(server, factory, model,
                                                                   typestore):
    server.set_model(model)
    q = cv.yaw_to_quaternion(0.7)
    resp = server.handle_plan(plan_request(factory, START, GOAL, goal_q=q), now=50.0)
    resp = cdr_round_trip(typestore, resp)
    path = cv.path_to_arrays(resp.plan)
    ref = model.generate(START, GOAL, negative_weight=0.0)
    np.testing.assert_allclose(path.positions, ref.position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(path.stamps, 50.0 + ref.t, atol=2e-9)
    np.testing.assert_allclose(path.orientations, np.tile(q, (len(ref.t), 1)), atol=1e-15)
    assert resp.plan.header.frame_id == "world"


def test_duration_and_n_points_parameters(factory, model):
    server = TrajectoryServerCore(factory, duration=3.0, n_points=40, negative_weight=0.0)
    server.set_model(model)
    res = server.plan(START, GOAL)
    ref = model.generate(START, GOAL, duration=3.0, n_points=40, negative_weight=0.0)
    default = model.generate(START, GOAL, negative_weight=0.0)
    assert res.ok
    np.testing.assert_array_equal(res.times, ref.t)
    np.testing.assert_array_equal(res.positions, ref.position)
    assert not np.array_equal(ref.t, default.t)


def test_negative_weight_dial_changes_plan_as_generate_does(server, model):
    negative = demo(0)[1].copy()
    negative[30:70, 2] += 0.05
    m = PNDMP(n_components=3, negative_weight=0.5, random_state=0).fit(
        [demo(k) for k in range(3)], [(demo(0)[0], negative)])
    server.set_model(m)
    assert server.check_negative_weight(0.8) is None
    server.set_negative_weight(0.8)
    res = server.plan(START, GOAL)
    ref = m.generate(START, GOAL, negative_weight=0.8)
    np.testing.assert_allclose(res.positions, ref.position, atol=1e-12)
    server.set_negative_weight(0.0)
    res0 = server.plan(START, GOAL)
    n = min(len(res0.positions), len(res.positions))   # settling tails differ in length
    assert np.abs(res0.positions[:n] - res.positions[:n]).max() > 1e-4


@pytest.mark.parametrize("value, message", [
    (-0.1, "negative_weight must be a finite value >= 0, got -0.1."),
    (float("nan"), "negative_weight must be a finite value >= 0, got nan."),
    (2.5, "negative_weight must be in [0, 2] (the model's max_negative_weight), got 2.5."),
    ("a", "negative_weight must be a float, got 'a'."),
])
def test_negative_weight_screen(server, value, message):
    assert server.check_negative_weight(value) == message


@pytest.mark.parametrize("start, goal, frame, expect", [
    ([np.nan, 0, 0], GOAL, "", "start must be finite"),
    (START, [0, np.inf, 0], "", "goal must be finite"),
    (START, GOAL, "map", "request.start frame_id must be 'world' (or empty), got 'map'."),
])
def test_bad_requests_get_an_empty_path_and_the_server_keeps_serving(server, factory, model,
                                                                     start, goal, frame,
                                                                     expect, caplog):
    server.set_model(model)
    with caplog.at_level("WARNING"):
        resp = server.handle_plan(plan_request(factory, start, goal, frame_id=frame), now=1.0)
    assert len(resp.plan.poses) == 0
    assert expect in caplog.text
    ok = server.handle_plan(plan_request(factory, START, GOAL), now=2.0)
    assert len(ok.plan.poses) > 0


def test_bad_model_json_is_refused_and_old_model_kept(server, model, caplog):
    server.set_model(model)
    with caplog.at_level("WARNING"):
        ok, msg = server.set_model_json("{not json")
    assert not ok and "refused, keeping model 1" in msg
    ok, msg = server.set_model_json(json.dumps({"format": "other"}))
    assert not ok and "model file format must be 'pndmp-model'" in msg
    assert server.model is model and server.model_version == 1


def test_model_topic_message_installs_a_new_version(server, factory, model):
    msg = factory.make("std_msgs/msg/String", data=json.dumps(model.to_dict()))
    server.on_model(msg)
    assert server.model_version == 1
    np.testing.assert_allclose(server.plan(START, GOAL).positions,
                               model.generate(START, GOAL, negative_weight=0.0).position,
                               atol=0)


def test_load_model_file(server, model, tmp_path):
    ok, msg = server.load_model_file(tmp_path / "absent.json")
    assert not ok and "not found" in msg
    model.save(tmp_path / "m.json")
    ok, _ = server.load_model_file(tmp_path / "m.json")
    assert ok and server.model_version == 1
    (tmp_path / "bad.json").write_text("{")
    ok, msg = server.load_model_file(tmp_path / "bad.json")
    assert not ok and server.model_version == 1


def test_model_must_be_three_dimensional(server):
    m2 = PNDMP(n_components=2, random_state=0).fit([np.column_stack([np.linspace(0, 1, 50)] * 2)])
    with pytest.raises(ValueError, match="model must have 3 dimensions"):
        server.set_model(m2)


def test_swap_during_plans_never_mixes_models(factory):
    """Plans answered while models are swapped equal one of the two models' plans exactly."""
    a = PNDMP(n_components=2, random_state=0).fit([demo(k, bump=0.1) for k in range(2)])
    b = PNDMP(n_components=2, random_state=0).fit([demo(k, bump=-0.1) for k in range(2)])
    refs = [m.generate(START, GOAL, negative_weight=0.0).position for m in (a, b)]
    text = [json.dumps(m.to_dict()) for m in (a, b)]
    server = TrajectoryServerCore(factory, negative_weight=0.0)
    server.set_model(a)
    stop = threading.Event()

    def swapper():
        k = 0
        while not stop.is_set():
            server.set_model_json(text[k % 2])
            k += 1

    th = threading.Thread(target=swapper)
    th.start()
    try:
        for _ in range(60):
            res = server.plan(START, GOAL)
            assert res.ok
            assert any(np.array_equal(res.positions, r) for r in refs)
    finally:
        stop.set()
        th.join()
    assert server.model_version > 2


def test_every_plan_served_is_published_on_planned_path(factory, model, typestore):
    published = []
    server = TrajectoryServerCore(factory, frame_id="world", negative_weight=0.0,
                                  publish=lambda name, msg: published.append((name, msg)))
    try:
        empty = server.handle_plan(plan_request(factory, START, GOAL), now=3.0)   # no model
        assert server.flush(timeout=5) and len(empty.plan.poses) == 0
        assert published == []                      # an empty answer is not a plan
        server.set_model(model)
        for now in (4.0, 5.0):
            resp = server.handle_plan(plan_request(factory, START, GOAL), now=now)
            assert server.flush(timeout=5)
            name, msg = published[-1]
            assert name == "planned_path"
            wire = typestore.serialize_cdr(msg, "nav_msgs/msg/Path")
            assert wire == typestore.serialize_cdr(resp.plan, "nav_msgs/msg/Path")
            assert cv.path_to_arrays(cdr_round_trip(typestore, msg)).stamp == now
        bad = server.handle_plan(plan_request(factory, [np.nan, 0, 0], GOAL), now=6.0)
        assert server.flush(timeout=5) and len(bad.plan.poses) == 0
        assert len(published) == 2
    finally:
        server.close()


def test_plans_are_published_only_while_planned_path_has_a_subscriber(factory, model):
    published = []
    subscribers = {"planned_path": 0}
    server = TrajectoryServerCore(factory, frame_id="world", negative_weight=0.0,
                                  publish=lambda name, msg: published.append(msg),
                                  subscriber_count=subscribers.__getitem__)
    try:
        server.set_model(model)
        server.on_planned_path_matched()                    # no plan yet: nothing to send
        first = server.handle_plan(plan_request(factory, START, GOAL), now=4.0)
        newest = server.handle_plan(plan_request(factory, START, GOAL + 0.01), now=5.0)
        assert server.flush(timeout=5) and published == []  # held: nobody listens
        subscribers["planned_path"] = 1                     # RViz opens
        server.on_planned_path_matched()
        assert server.flush(timeout=5)
        assert len(published) == 1 and published[0] == newest.plan != first.plan
        again = server.handle_plan(plan_request(factory, START, GOAL), now=6.0)
        assert server.flush(timeout=5) and published[-1] == again.plan and len(published) == 2
    finally:
        server.close()
