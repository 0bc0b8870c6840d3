"""demonstrations_markers, checked on the Jazzy visualization_msgs definitions (rosbags)."""
import numpy as np
import pytest
from ros_helpers import cdr_round_trip, demo, path_msg

from pndmp_ros import conversions as cv
from pndmp_ros._logic import DemoCollectorCore
from pndmp_ros._logic import markers as mk

GREEN, RED, GREY = (mk.LABEL_COLOURS[k] for k in ("positive", "negative", None))


@pytest.fixture
def collector(store, factory, tmp_path, published):
    c = DemoCollectorCore(store, model_path=tmp_path / "data" / "model.json", factory=factory,
                          publish=lambda name, msg: published.append((name, msg)),
                          model_params=dict(n_components=3, random_state=0))
    yield c
    c.shutdown()


def _arrays(published, typestore):
    """Every MarkerArray published, after a CDR round trip with the Jazzy type."""
    return [cdr_round_trip(typestore, msg) for name, msg in published
            if name == "demonstrations_markers"]


def _by_ns(array, ns):
    return {m.id: m for m in array.markers if m.ns == ns and m.action == mk.ADD}


def _colour(marker):
    c = marker.color
    return (c.r, c.g, c.b, c.a)


def _points(marker):
    return np.array([[p.x, p.y, p.z] for p in marker.points])


def _store_three(collector, factory):
    for k in range(3):
        t, p = demo(k)
        assert collector.on_demonstration(path_msg(factory, t, p, stamp=10.0 + k)).ok
    assert collector.label(True).ok          # demonstration 3 positive
    assert collector.label(False).ok         # demonstration 2 negative, 1 unlabelled


def test_one_line_strip_per_demonstration_coloured_by_label(collector, factory, store,
                                                            published, typestore):
    _store_three(collector, factory)
    array = _arrays(published, typestore)[-1]
    assert array.markers[0].action == mk.DELETEALL      # nothing stale stays in RViz
    strips = _by_ns(array, mk.NS_DEMONSTRATIONS)
    rows = {d.id: d for d in store.list()}
    assert set(strips) == set(rows)
    for demo_id, marker in strips.items():
        row = rows[demo_id]
        assert marker.type == mk.LINE_STRIP and marker.header.frame_id == "world"
        assert _colour(marker) == pytest.approx({"positive": GREEN, "negative": RED,
                                                 None: GREY}[row.label])
        np.testing.assert_array_equal(_points(marker), row.points)
        assert marker.scale.x == pytest.approx(mk.LINE_WIDTH)
        assert (marker.lifetime.sec, marker.lifetime.nanosec) == (0, 0)
    assert [rows[i].label for i in sorted(rows)] == [None, "negative", "positive"]


def test_republished_on_every_change_with_stable_ids(collector, factory, store, published,
                                                     typestore):
    t, p = demo(0)
    collector.on_demonstration(path_msg(factory, t, p))
    first = _by_ns(_arrays(published, typestore)[-1], mk.NS_DEMONSTRATIONS)
    assert _colour(next(iter(first.values()))) == pytest.approx(GREY)
    collector.label(True)
    t, p = demo(1)
    collector.on_demonstration(path_msg(factory, t, p, stamp=20.0))
    arrays = _arrays(published, typestore)
    assert len(arrays) == 3                       # stored, labelled, stored
    last = _by_ns(arrays[-1], mk.NS_DEMONSTRATIONS)
    (old_id,) = first
    assert old_id in last and len(last) == 2      # the first keeps its id
    assert _colour(last[old_id]) == pytest.approx(GREEN)
    np.testing.assert_array_equal(_points(last[old_id]), _points(first[old_id]))
    # a refused message changes nothing and publishes nothing
    collector.on_demonstration(path_msg(factory, t, p, frame_id="map"))
    assert len(_arrays(published, typestore)) == 3


def test_negative_rollout_shows_its_contacts_and_displaced_part(collector, factory, store,
                                                                published, typestore):
    t, p = demo(0)
    contact = {"point": p[50] + [0.0, 0.0, -0.01], "normal": [0.0, 0.0, -1.0], "depth": 0.02}
    collector.on_execute(path_msg(factory, t, p, stamp=200.0))
    collector.on_rollout_contacts(cv.contacts_to_path(factory, [contact],
                                                      frame_id="world", stamp=200.0))
    assert collector.on_rollout(path_msg(factory, t, p, stamp=200.0)).ok
    before = _arrays(published, typestore)[-1]
    (row,) = store.list(source="rollout")
    assert _colour(_by_ns(before, mk.NS_DEMONSTRATIONS)[row.id]) == pytest.approx(GREY)
    assert row.id not in _by_ns(before, mk.NS_DISPLACED)     # not a negative yet
    assert collector.mark_negative().ok
    array = _arrays(published, typestore)[-1]
    assert _colour(_by_ns(array, mk.NS_DEMONSTRATIONS)[row.id]) == pytest.approx(RED)
    contacts = _by_ns(array, mk.NS_CONTACTS)[row.id]
    assert contacts.type == mk.SPHERE_LIST
    np.testing.assert_allclose(_points(contacts), [contact["point"]], atol=1e-12)
    displaced = _by_ns(array, mk.NS_DISPLACED)[row.id]
    assert displaced.type == mk.SPHERE_LIST
    shown = _points(displaced)
    assert 0 < len(shown) <= 2 * collector.negative_window + 1
    # every shown point is a rollout sample moved along the contact normal (-z), near index 50
    index = [int(np.argmin(np.linalg.norm(p[:, :2] - q[:2], axis=1))) for q in shown]
    assert all(abs(i - 50) <= collector.negative_window for i in index)
    moved = shown - p[index]
    np.testing.assert_allclose(moved[:, :2], 0.0, atol=1e-9)
    assert np.all(moved[:, 2] < 0)


def test_markers_without_demonstrations_clear_the_display(factory, typestore):
    array = cdr_round_trip(typestore, mk.demonstration_markers(factory, []))
    assert [m.action for m in array.markers] == [mk.DELETEALL]


def test_cached_markers_are_reused_and_rebuilt_on_a_new_label(factory, store):
    t, p = demo(0)
    demo_id = store.add(p, t, frame_id="world")
    cache = {}
    first = mk.demonstration_markers(factory, store.list(), cache=cache).markers[1]
    again = mk.demonstration_markers(factory, store.list(), cache=cache).markers[1]
    assert again is first
    store.set_label(demo_id, "positive")
    relabelled = mk.demonstration_markers(factory, store.list(), cache=cache).markers[1]
    assert relabelled is not first and relabelled.color.g == pytest.approx(GREEN[1])


def test_displaced_part_keeps_only_the_moved_samples():
    base = np.zeros((5, 3))
    negative = base.copy()
    negative[2] = [0.0, 0.0, -0.004]
    negative[3] = [0.0, 1e-12, 0.0]          # below the tolerance
    np.testing.assert_array_equal(mk.displaced_part(negative, base), [[0.0, 0.0, -0.004]])
