"""Degenerate demonstrations are refused, and a refused message changes nothing stored."""
import re

import numpy as np
import pytest
from ros_helpers import demo, path_msg

from pndmp_ros._logic import DemoCollectorCore
from pndmp_ros.validation import BadInput, check_motion, extent


def _collector(store, factory, tmp_path, **kwargs):
    return DemoCollectorCore(store, model_path=tmp_path / "data" / "model.json",
                             factory=factory, publish=lambda name, msg: None, **kwargs)


@pytest.fixture
def collector(store, factory, tmp_path):
    c = _collector(store, factory, tmp_path)
    yield c
    c.shutdown()


def _snapshot(store):
    """Everything stored, comparable with ==."""
    return [(d.id, d.label, d.source, d.frame_id, d.points.tobytes(),
             None if d.times is None else d.times.tobytes(), d.labelled_at)
            for d in store.list()]


def _still(n=50, point=(0.4, -0.2, 0.3), jitter=0.0, seed=0):
    t = np.linspace(0.0, 2.0, n)
    p = np.tile(point, (n, 1)) + np.random.default_rng(seed).uniform(-jitter, jitter, (n, 3))
    return t, p


def _stored_state(collector, factory):
    """Two positives, a negative and one unlabelled demonstration (the newest)."""
    for k, label in enumerate((True, True, False, None)):
        t, p = demo(k)
        assert collector.on_demonstration(path_msg(factory, t, p, stamp=10.0 + k)).ok
        if label is not None:
            assert collector.label(label).ok


def test_a_path_that_does_not_move_is_refused_with_the_issue_wording(collector, factory,
                                                                     store, caplog):
    _stored_state(collector, factory)
    before = _snapshot(store)
    t, p = _still()
    with caplog.at_level("WARNING"):
        reply = collector.on_demonstration(path_msg(factory, t, p, stamp=50.0))
    expected = "the demonstration does not move: extent 0.0 mm, at least 1 mm is needed"
    assert not reply.ok and reply.message == f"demonstration refused, nothing stored: {expected}"
    assert expected in caplog.text
    assert _snapshot(store) == before


def test_jitter_under_the_minimum_extent_is_refused_and_above_it_stored(collector, factory,
                                                                        store):
    t, p = _still(jitter=0.0004)                        # +-0.4 mm: extent < 1 mm
    reply = collector.on_demonstration(path_msg(factory, t, p))
    assert not reply.ok
    assert re.search(r"extent 0\.\d mm, at least 1 mm is needed", reply.message)
    t, p = _still(jitter=0.002)                         # +-2 mm, no positive stored yet
    assert collector.on_demonstration(path_msg(factory, t, p)).ok
    assert store.counts()["total"] == 1


def test_a_tiny_motion_for_the_task_is_refused_once_positives_exist(collector, factory,
                                                                    store):
    _stored_state(collector, factory)
    before = _snapshot(store)
    distance = np.median([np.linalg.norm(d.points[-1] - d.points[0])
                          for d in store.list(label="positive")])
    t, p = demo(0)
    small = p[0] + (p - p[0]) * 0.02                    # the reach shrunk to 2 %
    reply = collector.on_demonstration(path_msg(factory, t, small, stamp=60.0))
    assert not reply.ok
    assert (f"the demonstration barely moves: extent {extent(small) * 1e3:.1f} mm, at least "
            f"5% of the stored positives' start-goal distance ({distance * 1e3:.1f} mm) is "
            f"needed") in reply.message
    assert _snapshot(store) == before
    larger = p[0] + (p - p[0]) * 0.2                    # 20 %: a short reach, accepted
    assert collector.on_demonstration(path_msg(factory, t, larger, stamp=61.0)).ok


def test_consecutive_duplicate_stamps_are_refused(collector, factory, store):
    _stored_state(collector, factory)
    before = _snapshot(store)
    t, p = demo(0, n=20)
    t[8] = t[7]
    reply = collector.on_demonstration(path_msg(factory, t, p, stamp=100.0))
    assert not reply.ok
    assert (f"demonstration stamps must increase strictly, got a duplicate stamp "
            f"{100.0 + t[7]:.9f} s at poses 7 and 8.") in reply.message
    assert _snapshot(store) == before
    # a path with no stamps at all (every stamp equal) is still taken, without times
    assert collector.on_demonstration(path_msg(factory, np.zeros(20), p)).ok


def test_a_frame_other_than_the_store_and_model_frame_is_refused(store, factory, tmp_path):
    first = _collector(store, factory, tmp_path)
    _stored_state(first, factory)
    first.shutdown()
    before = _snapshot(store)
    t, p = demo(0)
    # the same collector refuses another frame on the message
    again = _collector(store, factory, tmp_path)
    reply = again.on_demonstration(path_msg(factory, t, p, frame_id="map"))
    assert not reply.ok and "frame_id must be 'world' (or empty), got 'map'." in reply.message
    again.shutdown()
    # a collector restarted with another frame_id refuses to mix frames in its store
    moved = _collector(store, factory, tmp_path, frame_id="base_link")
    reply = moved.on_demonstration(path_msg(factory, t, p, frame_id="base_link"))
    assert not reply.ok
    assert ("demonstration frame_id must be the frame of the stored demonstrations and of the "
            "model trained on them ('world'), got 'base_link' (the frame_id parameter)"
            ) in reply.message
    reply = moved.on_rollout(path_msg(factory, t, p, frame_id="base_link", stamp=300.0))
    assert not reply.ok and "rollout frame_id must be the frame of the stored" in reply.message
    moved.shutdown()
    assert _snapshot(store) == before


def test_the_label_meant_for_a_refused_demonstration_labels_nothing(collector, factory,
                                                                    store):
    _stored_state(collector, factory)           # the newest demonstration is unlabelled
    before = _snapshot(store)
    t, p = _still()
    assert not collector.on_demonstration(path_msg(factory, t, p, stamp=70.0)).ok
    reply = collector.label(True)
    assert not reply.ok
    assert reply.message.startswith("nothing labelled: the last demonstration was refused "
                                    "(the demonstration does not move: extent 0.0 mm")
    assert _snapshot(store) == before           # the older unlabelled one stays unlabelled
    # asked again, the operator labels the most recent stored one
    (unlabelled,) = store.list(label=None)
    assert collector.label(True).ok
    assert store.get(unlabelled.id).label == "positive"


def test_refused_then_accepted_demonstration_is_the_one_labelled(collector, factory, store):
    t, p = _still()
    assert not collector.on_demonstration(path_msg(factory, t, p)).ok
    t, p = demo(0)
    reply = collector.on_demonstration(path_msg(factory, t, p))
    assert reply.ok
    assert collector.label(False).ok and store.get(reply.id).label == "negative"


def test_rollouts_that_do_not_move_are_kept(collector, factory, store):
    # a robot that did not move at all is what a negative is for: the rollout is stored
    t, p = _still()
    assert collector.on_rollout(path_msg(factory, t, p, stamp=400.0)).ok
    assert store.counts()["total"] == 1


def test_check_motion_messages():
    with pytest.raises(BadInput, match=re.escape(
            "the demonstration does not move: extent 0.0 mm, at least 1 mm is needed")):
        check_motion(np.ones((4, 3)), min_extent=0.001)
    with pytest.raises(BadInput, match=re.escape(
            "the path does not move: extent 0.5 mm, at least 2.5 mm is needed")):
        check_motion([[0, 0, 0], [0.0005, 0, 0]], min_extent=0.0025, name="path")
    check_motion([[0, 0, 0], [0.01, 0, 0]], min_extent=0.001, task_distance=0.1,
                 min_relative_extent=0.05)
    with pytest.raises(BadInput, match=re.escape(
            "extent 4.0 mm, at least 5% of the stored positives' start-goal distance "
            "(100.0 mm) is needed")):
        check_motion([[0, 0, 0], [0.004, 0, 0]], min_extent=0.001, task_distance=0.1,
                     min_relative_extent=0.05)


def test_extent_is_the_largest_axis_range():
    assert extent([[0, 0, 0], [0.3, -0.1, 0.05], [0.1, 0.2, 0.0]]) == pytest.approx(0.3)
    assert extent(np.zeros((0, 3))) == 0.0
