"""Tests of pndmp_ros.store: round trips, labels, WAL, durability under SIGKILL."""
import io
import os
import re
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pndmp_core.dagger import Contact
from pndmp_ros.store import DemoStore


def test_open_dir_creates_wal_database(tmp_path):
    s = DemoStore.open_dir(tmp_path / "a" / "b")
    s.close()
    path = tmp_path / "a" / "b" / "pndmp.db"
    assert path.exists()
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    conn.close()


def test_add_and_get_round_trip_every_field(store):
    rng = np.random.default_rng(0)
    points = rng.normal(size=(17, 3))
    times = np.cumsum(rng.uniform(0.01, 0.1, size=17))
    contacts = [Contact(index=4, point=np.array([0.1, 0.2, 0.3]),
                        normal=np.array([0.0, 0.0, -1.0]), depth=0.004)]
    t0 = time.time()
    plan = rng.normal(size=(20, 3))
    i = store.add(points, times, frame_id="world", source="rollout", stamp=12.5,
                  contacts=contacts, note="x", plan=plan, plan_times=np.arange(20.0))
    d = store.get(i)
    np.testing.assert_array_equal(d.plan, plan)
    np.testing.assert_array_equal(d.plan_times, np.arange(20.0))
    np.testing.assert_array_equal(d.points, points)
    np.testing.assert_array_equal(d.times, times)
    assert (d.frame_id, d.source, d.label, d.stamp, d.note) == ("world", "rollout", None,
                                                                12.5, "x")
    assert t0 <= d.arrived <= time.time()
    assert d.contacts == [{"index": 4, "point": [0.1, 0.2, 0.3], "normal": [0.0, 0.0, -1.0],
                           "depth": 0.004}]


def test_points_are_copied_not_aliased(store):
    points = np.ones((3, 2))
    i = store.add(points, frame_id="world")
    points[0, 0] = 99.0
    assert store.get(i).points[0, 0] == 1.0


@settings(max_examples=15, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 40), st.integers(1, 7)),
              elements=st.floats(-1e6, 1e6, allow_nan=False)))
def test_points_round_trip_bit_exact(tmp_path_factory, points):
    s = DemoStore.open_dir(tmp_path_factory.mktemp("h"))
    i = s.add(points, frame_id="f")
    got = s.get(i).points
    s.close()
    assert got.shape == points.shape
    assert got.tobytes() == np.ascontiguousarray(points).tobytes()


def test_ids_increase_in_order_of_arrival(store):
    ids = [store.add(np.zeros((2, 2)) + k, frame_id="world") for k in range(5)]
    assert ids == sorted(ids)
    assert [d.id for d in store.list()] == ids


def test_label_latest_unlabelled_labels_most_recent_operator_demo(store):
    a = store.add(np.zeros((2, 2)), frame_id="w")
    b = store.add(np.ones((2, 2)), frame_id="w")
    store.add(np.ones((2, 2)), frame_id="w", source="rollout")
    assert store.label_latest_unlabelled("positive") == b
    assert store.label_latest_unlabelled("negative") == a
    assert store.label_latest_unlabelled("positive") is None
    assert store.get(a).label == "negative"
    assert store.get(b).label == "positive"
    assert store.get(b).labelled_at is not None


def test_labelled_and_counts(store):
    store.add(np.zeros((2, 2)), frame_id="w", label="positive")
    store.add(np.zeros((2, 2)), frame_id="w", label="negative", source="rollout")
    store.add(np.zeros((2, 2)), frame_id="w")
    pos, neg = store.labelled()
    assert [d.label for d in pos] == ["positive"]
    assert [d.source for d in neg] == ["rollout"]
    assert store.counts() == {"total": 3, "positive": 1, "negative": 1, "unlabelled": 1,
                              "operator": 2, "rollout": 1}


def test_latest_find_by_stamp_and_derived(store):
    r1 = store.add(np.zeros((2, 3)), frame_id="w", source="rollout", stamp=1.0)
    r2 = store.add(np.zeros((2, 3)), frame_id="w", source="rollout", stamp=2.0)
    n = store.add(np.ones((2, 3)), frame_id="w", source="rollout", label="negative",
                  derived_from=r2)
    assert store.latest(source="rollout").id == r2
    assert store.find_by_stamp(1.0).id == r1
    assert store.find_by_stamp(3.0) is None
    assert [d.id for d in store.derived(r2)] == [n]


def test_set_contacts_replaces(store):
    i = store.add(np.zeros((3, 3)), frame_id="w", source="rollout")
    store.set_contacts(i, [{"index": 1, "point": [0, 0, 0], "normal": [1, 0, 0],
                            "depth": 0.0}])
    assert store.get(i).contacts[0]["normal"] == [1.0, 0.0, 0.0]


def test_model_records(store):
    assert store.latest_model() is None
    store.record_model("/tmp/a.json", [1, 2], [])
    store.record_model("/tmp/b.json", [1, 2], [3])
    rec = store.latest_model()
    assert (rec.path, rec.positive_ids, rec.negative_ids) == ("/tmp/b.json", [1, 2], [3])


@pytest.mark.parametrize("kwargs, message", [
    (dict(points=np.zeros((0, 2))), "points must be a 2-D array with at least one row, got "
                                    "shape (0, 2)."),
    (dict(points=np.zeros(3)), "points must be a 2-D array with at least one row, got shape "
                               "(3,)."),
    (dict(points=[[0.0, np.nan]]), "points must contain only finite values, got NaN or inf."),
    (dict(points=np.zeros((2, 2)), times=[0.0]), "times must have shape (2,), got (1,)."),
    (dict(points=np.zeros((2, 2)), times=[0.0, np.inf]),
     "times must contain only finite values, got NaN or inf."),
    (dict(points=np.zeros((2, 2)), source="robot"),
     "source must be one of 'operator', 'rollout', got 'robot'."),
    (dict(points=np.zeros((2, 2)), plan=np.zeros((3, 3)), plan_times=np.zeros(3)),
     "plan must have 2 columns like points, got 3."),
    (dict(points=np.zeros((2, 2)), label="good"),
     "label must be one of 'positive', 'negative' or None, got 'good'."),
])
def test_add_rejects_bad_input_and_stores_nothing(store, kwargs, message):
    kwargs.setdefault("frame_id", "w")
    with pytest.raises(ValueError, match=re.escape(message)):
        store.add(**kwargs)
    assert store.counts()["total"] == 0


def test_missing_ids_raise_keyerror(store):
    with pytest.raises(KeyError):
        store.get(42)
    with pytest.raises(KeyError):
        store.set_label(42, "positive")


def test_export_import_round_trip_remaps_derived(tmp_path, store):
    r = store.add(np.arange(6.0).reshape(3, 2), [0.0, 0.5, 1.0], frame_id="w",
                  source="rollout", stamp=3.0, plan=np.ones((4, 2)), plan_times=np.arange(4.0))
    store.add(np.ones((3, 2)), frame_id="w", source="rollout", label="negative",
              derived_from=r)
    store.add(np.zeros((2, 2)), frame_id="w", label="positive")
    buf = io.StringIO()
    assert store.export_jsonl(buf) == 3
    other = DemoStore.open_dir(tmp_path / "other")
    other.add(np.zeros((2, 2)), frame_id="w")  # ids of the import are shifted by one
    new_ids = other.import_jsonl(io.StringIO(buf.getvalue()))
    assert len(new_ids) == 3
    a, b, c = (other.get(i) for i in new_ids)
    np.testing.assert_array_equal(a.points, store.get(r).points)
    np.testing.assert_array_equal(a.times, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(a.plan, np.ones((4, 2)))
    assert b.derived_from == a.id
    assert (c.label, c.source) == ("positive", "operator")
    other.close()


def test_import_rejects_a_bad_line(store):
    with pytest.raises(ValueError, match=re.escape("import line 1 must be a demonstration")):
        store.import_jsonl(io.StringIO('{"points": [[1, 2]]}\n'))


def test_two_connections_see_each_others_commits(tmp_path):
    a = DemoStore.open_dir(tmp_path)
    b = DemoStore.open_dir(tmp_path)
    i = a.add(np.zeros((2, 2)), frame_id="w")
    b.set_label(i, "positive")
    assert a.get(i).label == "positive"
    a.close()
    b.close()


_WRITER = textwrap.dedent("""
    import sys
    import numpy as np
    from pndmp_ros.store import DemoStore
    store = DemoStore.open_dir(sys.argv[1])
    k = 0
    while True:
        pts = np.full((50, 3), float(k))
        i = store.add(pts, np.arange(50) * 0.01, frame_id="world")
        if k % 3 == 0:
            store.set_label(i, "positive" if k % 2 else "negative")
        # acknowledged: the id and label are reported only after the commit returned
        sys.stdout.write(f"{i} {k}\\n")
        sys.stdout.flush()
        k += 1
""")


def test_sigkill_loses_nothing_acknowledged(tmp_path):
    env = dict(os.environ)
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(tmp_path)],
                            stdout=subprocess.PIPE, text=True, env=env)
    acked = []
    deadline = time.monotonic() + 30.0
    try:
        while len(acked) < 60 and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            acked.append(tuple(int(v) for v in line.split()))
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    assert len(acked) == 60, "the writer did not acknowledge 60 items in 30 s"
    store = DemoStore.open_dir(tmp_path)
    for demo_id, k in acked:
        d = store.get(demo_id)
        np.testing.assert_array_equal(d.points, np.full((50, 3), float(k)))
        if k % 3 == 0:
            assert d.label == ("positive" if k % 2 else "negative")
    # the database is consistent after the kill
    conn = sqlite3.connect(os.path.join(tmp_path, "pndmp.db"))
    assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    conn.close()
    store.close()


def test_close_checkpoints_the_wal_into_the_database_file(tmp_path):
    folder = tmp_path / "data"
    s = DemoStore.open_dir(folder)
    ids = [s.add(np.full((3, 3), float(k)), frame_id="world") for k in range(5)]
    s.set_label(ids[2], "positive")
    wal = folder / "pndmp.db-wal"
    assert wal.exists() and wal.stat().st_size > 0       # the commits sit in the WAL
    s.close()
    assert not wal.exists() or wal.stat().st_size == 0
    assert s.closed
    s.close()                                             # a second close is a no-op
    with pytest.raises(sqlite3.ProgrammingError):
        s.counts()
    # the database file alone holds everything
    copy = tmp_path / "copy"
    copy.mkdir()
    (copy / "pndmp.db").write_bytes((folder / "pndmp.db").read_bytes())
    with DemoStore.open_dir(copy) as again:
        assert [d.id for d in again.list()] == ids
        assert again.get(ids[2]).label == "positive"


def test_a_version_1_store_is_migrated_and_keeps_its_rows(tmp_path):
    """A store written before orientations (schema 1) opens, keeps its rows, takes new ones."""
    import sqlite3

    path = tmp_path / "old" / "pndmp.db"
    path.parent.mkdir()
    conn = sqlite3.connect(path)
    conn.execute("PRAGMA journal_mode=WAL")
    conn.executescript("""
CREATE TABLE demonstrations (
    id INTEGER PRIMARY KEY AUTOINCREMENT, arrived REAL NOT NULL, source TEXT NOT NULL,
    label TEXT, labelled_at REAL, frame_id TEXT NOT NULL, stamp REAL,
    n_points INTEGER NOT NULL, n_dims INTEGER NOT NULL, points BLOB NOT NULL, times BLOB,
    derived_from INTEGER REFERENCES demonstrations(id), contacts TEXT NOT NULL DEFAULT '[]',
    plan_n INTEGER, plan_points BLOB, plan_times BLOB, note TEXT NOT NULL DEFAULT '');
PRAGMA user_version=1;
""")
    points = np.arange(6.0).reshape(2, 3)
    conn.execute("INSERT INTO demonstrations (arrived, source, label, frame_id, n_points, "
                 "n_dims, points) VALUES (1.0, 'operator', 'positive', 'world', 2, 3, ?)",
                 (points.astype("<f8").tobytes(),))
    conn.commit()
    conn.close()
    with DemoStore(str(path)) as store:
        (old,) = store.list()
        np.testing.assert_array_equal(old.points, points)
        assert old.orientations is None and old.label == "positive"
        quats = np.tile([1.0, 0.0, 0.0, 0.0], (2, 1))
        new = store.add(points, [0.0, 1.0], frame_id="world", orientations=quats)
        np.testing.assert_array_equal(store.get(new).orientations, quats)
        times, pts, q = store.get(new).as_training_demo()
        np.testing.assert_array_equal(q, quats)
        version = store._conn.execute("PRAGMA user_version").fetchone()[0]
    assert version == 2


def test_orientations_must_be_unit_quaternions_per_sample(store):
    with pytest.raises(ValueError, match=r"orientations must be finite with shape \(2, 4\)"):
        store.add(np.zeros((2, 3)), [0.0, 1.0], frame_id="world", orientations=np.ones((3, 4)))
    with pytest.raises(ValueError, match="orientations must be unit quaternions"):
        store.add(np.zeros((2, 3)), [0.0, 1.0], frame_id="world",
                  orientations=np.ones((2, 4)))
    assert store.counts()["total"] == 0
