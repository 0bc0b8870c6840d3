"""Tests of the demonstration collector's plain class (no ROS)."""
import json
import os
import threading

import numpy as np
import pytest
from ros_helpers import GOAL, START, demo, path_msg

from pndmp_core.dagger import Contact, informative_negative
from pndmp_core.pndmp import PNDMP
from pndmp_ros.store import DemoStore
from pndmp_ros import conversions as cv
from pndmp_ros._logic import DemoCollectorCore

PARAMS = dict(n_components=3, negative_weight=0.5, random_state=0)


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


@pytest.fixture
def collector(store, factory, tmp_path, published):
    c = DemoCollectorCore(store, model_path=tmp_path / "data" / "model.json", factory=factory,
                          publish=lambda name, msg: published.append((name, msg)),
                          model_params=PARAMS, clock=FakeClock())
    yield c
    c.shutdown()


def _on(published, topic):
    """The messages published on ``topic``."""
    return [msg for name, msg in published if name == topic]


def _add_demos(collector, factory, n=3, label=True):
    for k in range(n):
        t, p = demo(k)
        reply = collector.on_demonstration(path_msg(factory, t, p, stamp=10.0 + k))
        assert reply.ok, reply.message
        if label:
            assert collector.label(True).ok


def test_demonstration_is_stored_before_the_callback_returns(collector, factory, store):
    t, p = demo(0)
    reply = collector.on_demonstration(path_msg(factory, t, p, stamp=10.0))
    assert reply.ok
    # a second connection sees the committed row at once
    other = DemoStore(store.path)
    d = other.get(reply.id)
    other.close()
    np.testing.assert_array_equal(d.points, p)
    np.testing.assert_allclose(d.times, t, atol=2e-9)
    assert (d.source, d.label, d.frame_id) == ("operator", None, "world")


def test_demonstration_without_stamps_is_kept_without_times(collector, factory, store):
    p = demo(0)[1]
    reply = collector.on_demonstration(path_msg(factory, np.zeros(len(p)), p))
    assert reply.ok and store.get(reply.id).times is None


def _bad_paths(factory):
    t, p = demo(0, n=20)
    nan = p.copy()
    nan[3, 1] = np.nan
    inf = p.copy()
    inf[5, 2] = np.inf
    decreasing = t.copy()
    decreasing[7] = decreasing[5]
    return [
        ("empty", path_msg(factory, t[:0], p[:0]), "must have at least 2 poses, got 0."),
        ("one pose", path_msg(factory, t[:1], p[:1]), "must have at least 2 poses, got 1."),
        ("nan", path_msg(factory, t, nan), "positions must be finite, got 1 NaN or inf values."),
        ("inf", path_msg(factory, t, inf), "positions must be finite, got 1 NaN or inf values."),
        ("wrong frame", path_msg(factory, t, p, frame_id="map"),
         "frame_id must be 'world' (or empty), got 'map'."),
        ("decreasing stamps", path_msg(factory, decreasing, p),
         f"stamps must increase strictly, got {100 + t[5]:.9f} s at pose 7 after "
         f"{100 + t[6]:.9f} s."),
    ]


@pytest.mark.parametrize("case", range(6))
def test_bad_demonstrations_are_refused_and_nothing_is_lost(collector, factory, store, case,
                                                            caplog):
    _add_demos(collector, factory, n=1)
    name, msg, expected = _bad_paths(factory)[case]
    with caplog.at_level("WARNING"):
        reply = collector.on_demonstration(msg)
    assert not reply.ok, name
    assert expected in reply.message and expected in caplog.text
    assert store.counts()["total"] == 1
    # the collector keeps serving
    t, p = demo(1)
    assert collector.on_demonstration(path_msg(factory, t, p)).ok
    assert store.counts()["total"] == 2


def test_a_million_poses_are_refused_without_reading_them(collector, factory, store):
    pose = cv.pose_stamped(factory, [0.0, 0.0, 0.0], frame_id="world", stamp=0.0)
    msg = factory.make("nav_msgs/msg/Path", header=cv.make_header(factory, 0.0, "world"),
                       poses=[pose] * 1_000_000)
    reply = collector.on_demonstration(msg)
    assert not reply.ok
    assert "must have at most 10000 poses, got 1000000." in reply.message
    assert store.counts()["total"] == 0


def test_label_with_nothing_to_label_fails_clearly(collector, factory):
    req = factory.make("std_srvs/srv/SetBool_Request", data=True)
    resp = collector.handle_label(req)
    assert not resp.success
    assert resp.message.startswith("nothing to label: no unlabelled demonstration")


def test_label_labels_the_most_recent_unlabelled(collector, factory, store):
    _add_demos(collector, factory, n=2, label=False)
    ids = [d.id for d in store.list()]
    resp = collector.handle_label(factory.make("std_srvs/srv/SetBool_Request", data=False))
    assert resp.success and f"demonstration {ids[1]} labelled negative" in resp.message
    assert "0 positive, 1 negative, 1 unlabelled" in resp.message
    resp = collector.handle_label(factory.make("std_srvs/srv/SetBool_Request", data=True))
    assert resp.success and store.get(ids[0]).label == "positive"


def test_retrain_with_no_positives_fails_and_keeps_serving(collector, factory, store, published):
    t, p = demo(0)
    collector.on_demonstration(path_msg(factory, t, p))
    collector.label(False)
    resp = collector.handle_retrain(factory.make("std_srvs/srv/Trigger_Request"))
    assert not resp.success
    assert resp.message.startswith("retrain needs at least one positive demonstration, got 0")
    assert _on(published, "model") == [] and not os.path.exists(collector.model_path)
    assert collector.on_demonstration(path_msg(factory, t, p)).ok


def test_retrain_saves_publishes_and_matches_a_direct_fit(collector, factory, published):
    _add_demos(collector, factory)
    resp = collector.handle_retrain(factory.make("std_srvs/srv/Trigger_Request"))
    assert resp.success, resp.message
    assert "fresh fit" in resp.message
    (msg,) = _on(published, "model")
    with open(collector.model_path, encoding="utf-8") as fh:
        assert fh.read() == msg.data
    served = PNDMP.from_dict(json.loads(msg.data))
    direct = PNDMP(**PARAMS).fit([demo(k) for k in range(3)])
    np.testing.assert_allclose(served.generate(START, GOAL).position,
                               direct.generate(START, GOAL).position, atol=1e-6)
    # no temporary file is left beside the model
    folder = os.path.dirname(collector.model_path)
    assert [f for f in os.listdir(folder) if f.startswith(".tmp-")] == []


def test_second_retrain_warm_starts_with_only_the_new_negative(collector, factory, store):
    _add_demos(collector, factory)
    assert collector.retrain().ok
    first = PNDMP.load(collector.model_path)
    t, p = demo(0)
    neg = p.copy()
    neg[30:70, 2] += 0.05
    collector.on_demonstration(path_msg(factory, t, neg))
    collector.label(False)
    reply = collector.retrain()
    assert reply.ok and "warm start, +0 positives, +1 negatives" in reply.message
    ref = first.partial_fit(negatives=[(store.list()[-1].times, neg)])
    got = PNDMP.load(collector.model_path)
    np.testing.assert_allclose(got.generate(START, GOAL).position,
                               ref.generate(START, GOAL).position, atol=1e-9)


def test_restarted_collector_warm_starts_from_the_saved_model(store, factory, tmp_path):
    path = tmp_path / "data" / "model.json"
    c1 = DemoCollectorCore(store, model_path=path, factory=factory, model_params=PARAMS)
    _add_demos(c1, factory)
    assert c1.retrain().ok
    c1.shutdown()
    c2 = DemoCollectorCore(store, model_path=path, factory=factory, model_params=PARAMS)
    t, p = demo(5)
    c2.on_demonstration(path_msg(factory, t, p))
    c2.label(True)
    reply = c2.retrain()
    c2.shutdown()
    assert reply.ok and "warm start, +1 positives, +0 negatives" in reply.message


def test_collector_answers_while_retrain_runs_on_its_worker(collector, factory, store):
    _add_demos(collector, factory)
    release = threading.Event()
    seen = {}

    def slow_listener(text):
        seen["thread"] = threading.current_thread().name
        release.wait(30)

    collector.model_listeners.append(slow_listener)
    future = collector.request_retrain()
    try:
        # while the retrain is held, the collector stores, labels and queues
        t, p = demo(4)
        for _ in range(3):
            assert collector.on_demonstration(path_msg(factory, t, p)).ok
            assert collector.label(True).ok
        assert not future.done()
        assert store.counts()["positive"] == 6
        again = collector.request_retrain()
        assert collector.request_retrain() is again      # queued requests share one run
    finally:
        release.set()
    assert future.result(30).ok and again.result(30).ok
    assert seen["thread"].startswith("pndmp-retrain")


def _rollout(factory, collector, *, stamp, cut=None, contacts=(), plan=True):
    t, p = demo(0)
    if plan:
        collector.on_execute(path_msg(factory, t, p, stamp=stamp))
    n = len(t) if cut is None else cut
    collector.on_rollout_contacts(cv.contacts_to_path(factory, contacts,
                                                      frame_id="world", stamp=stamp))
    return collector.on_rollout(path_msg(factory, t[:n], p[:n], stamp=stamp)), t, p


def test_mark_negative_builds_the_informative_negative(collector, factory, store):
    contact = {"point": demo(0)[1][39] + [0, 0, -0.01], "normal": [0.0, 0.0, -1.0],
               "depth": 0.02}
    reply, t, p = _rollout(factory, collector, stamp=200.0, cut=40, contacts=[contact])
    assert reply.ok
    assert collector.mark_negative().ok
    (row,) = store.list(source="rollout")
    assert row.label == "negative" and len(row.points) == 40
    np.testing.assert_array_equal(row.plan, p)
    _, negatives, _, neg_ids = collector.training_set()
    expected = informative_negative(
        p, [Contact(index=39, point=np.asarray(contact["point"]), normal=np.array([0, 0, -1.0]),
                    depth=0.02)], push=collector.negative_push, window=30, executed=p[:40])
    assert collector.negative_push == 0.5
    (negative,) = negatives
    assert neg_ids == [row.id]
    np.testing.assert_allclose(negative["times"], t, atol=2e-9)
    np.testing.assert_allclose(negative["positions"], expected, atol=1e-9)
    # forces are extracted with the planned start and goal (docs/method.md, 7.1)
    np.testing.assert_array_equal(negative["start"], p[0])
    np.testing.assert_array_equal(negative["goal"], p[-1])


def test_rollout_without_contacts_is_used_as_executed_then_planned(collector, factory, store):
    _rollout(factory, collector, stamp=201.0, cut=30, contacts=[])
    assert collector.mark_negative().ok
    _, negatives, _, _ = collector.training_set()
    np.testing.assert_allclose(negatives[0]["positions"], demo(0)[1])
    np.testing.assert_array_equal(negatives[0]["goal"], demo(0)[1][-1])


def test_the_planned_goal_changes_the_fit(store, factory, tmp_path):
    """A negative learnt with its planned goal differs from one learnt with its end point."""
    c = DemoCollectorCore(store, model_path=tmp_path / "m.json", factory=factory,
                          model_params=PARAMS)
    _add_demos(c, factory)
    t, p = demo(0)
    cut = p.copy()
    cut[60:] = p[59]                     # the rollout stopped at pose 59 and stayed there
    positives, _, _, _ = c.training_set()
    negative = {"times": t, "positions": cut, "start": p[0], "goal": p[-1]}
    with_goal = PNDMP(**PARAMS).fit(positives, [negative])
    with_end = PNDMP(**PARAMS).fit(positives, [(t, cut)])
    a = with_goal.generate(START, GOAL).position
    b = with_end.generate(START, GOAL).position
    n = min(len(a), len(b))
    assert len(a) != len(b) or np.abs(a[:n] - b[:n]).max() > 1e-6
    c.shutdown()


def test_contacts_arriving_after_their_rollout_are_attached(collector, factory, store):
    t, p = demo(0)
    collector.on_rollout(path_msg(factory, t, p, stamp=300.0))
    contact = {"point": p[50], "normal": [1.0, 0.0, 0.0], "depth": 0.01}
    collector.on_rollout_contacts(cv.contacts_to_path(factory, [contact],
                                                      frame_id="world", stamp=300.0))
    (row,) = store.list(source="rollout")
    assert len(row.contacts) == 1 and row.contacts[0]["index"] == 50
    assert row.contacts[0]["depth"] == pytest.approx(0.01)


@pytest.mark.parametrize("contacts_first", [True, False])
def test_a_contacts_time_names_its_rollout_sample_not_the_nearest_point(
        collector, factory, store, contacts_first):
    """The contact point is on the hand, up to 10 cm from the tip: a sample far from it in
    time can be the nearest in space. The pose stamp says when it happened."""
    t, p = demo(0)
    # touched at sample 20, at the point where the tip will be at sample 70
    contact = {"point": p[70], "normal": [1.0, 0.0, 0.0], "depth": 0.01,
               "time": float(t[20] - t[0])}
    msg = cv.contacts_to_path(factory, [contact], frame_id="world", stamp=300.0)
    rollout = path_msg(factory, t, p, stamp=300.0)
    if contacts_first:
        collector.on_rollout_contacts(msg)
        collector.on_rollout(rollout)
    else:
        collector.on_rollout(rollout)
        collector.on_rollout_contacts(msg)
    (row,) = store.list(source="rollout")
    assert [c["index"] for c in row.contacts] == [20]
    # without the time (a PoseArray of the same contacts, or a zero stamp): the nearest point
    no_time = cv.contacts_to_path(factory, [dict(contact, time=None)], frame_id="world",
                                  stamp=301.0)
    collector.on_rollout_contacts(no_time)
    collector.on_rollout(path_msg(factory, t, p, stamp=301.0))
    assert [c["index"] for c in store.list(source="rollout")[-1].contacts] == [70]


def test_mark_before_its_rollout_marks_the_next_one(collector, factory, store):
    reply = collector.on_mark_negative(factory.make("std_msgs/msg/Empty"))
    assert not reply.ok and "the next rollout within 5 s will be marked negative" in reply.message
    _rollout(factory, collector, stamp=400.0)
    assert store.list(source="rollout")[0].label == "negative"


def test_a_mark_waits_only_mark_timeout(collector, factory, store):
    collector.mark_negative()
    collector.clock.t += 6.0
    _rollout(factory, collector, stamp=401.0)
    assert store.list(source="rollout")[0].label is None


def test_retrain_on_negative_runs_in_the_background(store, factory, tmp_path):
    c = DemoCollectorCore(store, model_path=tmp_path / "m.json", factory=factory,
                          model_params=PARAMS, retrain_on_negative=True)
    done = threading.Event()
    c.model_listeners.append(lambda text: done.set())
    _add_demos(c, factory)
    _rollout(factory, c, stamp=500.0, contacts=[{"point": demo(0)[1][60], "depth": 0.01,
                                                 "normal": [0, 0, -1.0]}])
    assert c.mark_negative().ok
    assert done.wait(60)
    c.shutdown()
    rec = store.latest_model()
    assert len(rec.negative_ids) == 1 and len(rec.positive_ids) == 3


def test_bad_rollouts_and_contacts_are_refused(collector, factory, store):
    name, msg, expected = _bad_paths(factory)[2]
    reply = collector.on_rollout(msg)
    assert not reply.ok and expected in reply.message
    bad = cv.contacts_to_path(factory, [{"point": [np.nan, 0, 0], "normal": [1, 0, 0],
                                         "depth": 0.0}], frame_id="world", stamp=1.0)
    assert not collector.on_rollout_contacts(bad).ok
    assert store.counts()["total"] == 0


def test_target_mode_replays_the_task_rollouts_into_one_negative(collector, factory, store):
    from pndmp_core.dagger import target_negatives_for
    assert collector.negative_mode == "target"
    _add_demos(collector, factory)
    assert collector.retrain().ok
    t, p = demo(0)
    contacts = [{"point": p[i], "normal": [0.0, 0.0, -1.0], "depth": 0.01} for i in (45, 50, 55)]
    for k, stamp in enumerate((200.0, 201.0)):
        _rollout(factory, collector, stamp=stamp, contacts=contacts)
        assert collector.mark_negative().ok
        reply = collector.retrain()
        assert reply.ok and "warm start, +0 positives, +1 negatives" in reply.message
        _, negatives, _, neg_ids = collector.training_set()
        assert len(neg_ids) == k + 1 and len(negatives) == 1     # one negative per task
        model = collector._trained[0]
        assert len(model.negative_samples_) == 1                # replaced, not added
    # independent of the collector: replay both failures into one target state by hand
    state = target_negatives_for(model, p[0], p[-1], duration=float(t[-1]), n_points=len(t),
                                 push=collector.target_push, gain=collector.target_gain,
                                 window=collector.negative_window, ramp=collector.target_ramp)
    from pndmp_core.dagger import Contact
    cs = [Contact(i, p[i], np.array([0.0, 0.0, -1.0]), 0.01) for i in (45, 50, 55)]
    for _ in range(2):
        state.add_failure(p, cs, deficit=0.01 + collector.target_margin)
    (neg,) = negatives
    np.testing.assert_allclose(neg["positions"], state.negative(), atol=1e-12)
    # the negative goes into the obstacle (-z) from the lambda = 0 plan, not from the rollout
    assert neg["positions"][50, 2] < state.p0[50, 2] - 0.01


def test_informative_mode_keeps_one_negative_per_rollout(store, factory, tmp_path):
    c = DemoCollectorCore(store, model_path=tmp_path / "m.json", factory=factory,
                          model_params=PARAMS, negative_mode="informative")
    try:
        _add_demos(c, factory)
        assert c.retrain().ok
        contact = {"point": demo(0)[1][50], "normal": [0.0, 0.0, -1.0], "depth": 0.01}
        for stamp in (200.0, 201.0):
            _rollout(factory, c, stamp=stamp, contacts=[contact])
            assert c.mark_negative().ok
        _, negatives, _, neg_ids = c.training_set()
        assert len(negatives) == len(neg_ids) == 2
        assert c.retrain().ok and len(c._trained[0].negative_samples_) == 2
    finally:
        c.shutdown()
    with pytest.raises(ValueError, match="negative_mode must be one of 'target', "
                                         "'informative', got 'plan'."):
        DemoCollectorCore(store, model_path=tmp_path / "m.json", negative_mode="plan")
