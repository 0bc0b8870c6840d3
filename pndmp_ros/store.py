"""The demonstration store: SQLite in WAL mode, one file under a data folder.

Every demonstration (an operator's demonstration or an executed rollout) is one row with its
points, times, frame, label, source and time of arrival. A write method returns only after
its transaction has been committed (``synchronous=FULL``), so a process killed at any moment
loses nothing that a caller was told had been stored. Readers never block the writer (WAL).

Labels: ``None`` (unlabelled), ``"positive"`` or ``"negative"``. Sources: ``"operator"`` (a
demonstration from the ``demonstrations`` topic) or ``"rollout"`` (an executed path, and the
negatives built from one, which point to it through ``derived_from``).

The store also keeps a log of the models trained from it (``models`` table): which
demonstrations each model was fitted on, so that a retrain can warm-start from the last
model with only the new demonstrations.
"""
from __future__ import annotations

import json
import logging
import os
import sqlite3
import threading
import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

__all__ = ["Demonstration", "DemoStore", "ModelRecord", "LABELS", "SOURCES", "DB_NAME"]

logger = logging.getLogger(__name__)

LABELS = ("positive", "negative")
SOURCES = ("operator", "rollout")
DB_NAME = "pndmp.db"
SCHEMA_VERSION = 2
# what opening a store of an older version does to it, in one transaction
_MIGRATIONS = {
    1: "ALTER TABLE demonstrations ADD COLUMN orientations BLOB",   # v2: recorded orientations
}

_SCHEMA = """
CREATE TABLE IF NOT EXISTS demonstrations (
    id           INTEGER PRIMARY KEY AUTOINCREMENT,
    arrived      REAL    NOT NULL,
    source       TEXT    NOT NULL CHECK (source IN ('operator', 'rollout')),
    label        TEXT             CHECK (label IS NULL OR label IN ('positive', 'negative')),
    labelled_at  REAL,
    frame_id     TEXT    NOT NULL,
    stamp        REAL,
    n_points     INTEGER NOT NULL,
    n_dims       INTEGER NOT NULL,
    points       BLOB    NOT NULL,
    times        BLOB,
    derived_from INTEGER REFERENCES demonstrations(id),
    contacts     TEXT    NOT NULL DEFAULT '[]',
    plan_n       INTEGER,
    plan_points  BLOB,
    plan_times   BLOB,
    note         TEXT    NOT NULL DEFAULT '',
    orientations BLOB
);
CREATE INDEX IF NOT EXISTS demonstrations_source ON demonstrations (source, id);
CREATE TABLE IF NOT EXISTS models (
    id           INTEGER PRIMARY KEY AUTOINCREMENT,
    created      REAL    NOT NULL,
    path         TEXT    NOT NULL,
    positive_ids TEXT    NOT NULL,
    negative_ids TEXT    NOT NULL,
    note         TEXT    NOT NULL DEFAULT ''
);
"""


@dataclass
class Demonstration:
    """One stored demonstration.

    Attributes
    ----------
    id : int
        Row id, increasing in order of arrival.
    points : ndarray of shape (n_samples, n_dims)
        Positions, in the units of the frame (metres for ROS paths).
    times : ndarray of shape (n_samples,) or None
        Times in seconds from the first sample; None when the demonstration came without
        usable stamps.
    frame_id : str
        Frame of the points.
    source : {"operator", "rollout"}
    label : {"positive", "negative"} or None
    arrived : float
        Time of arrival, seconds since the Unix epoch.
    stamp : float or None
        Header stamp of the message, in seconds (ROS time).
    derived_from : int or None
        Id of the rollout a built negative comes from.
    contacts : list of dict
        Contacts of a rollout, each ``{"index", "point", "normal", "depth"}``.
    labelled_at : float or None
        When the label was set, seconds since the Unix epoch.
    plan : ndarray of shape (n_plan, n_dims) or None
        For a rollout: the path it was asked to execute (to extend one cut short).
    plan_times : ndarray of shape (n_plan,) or None
    note : str
    """

    id: int
    points: np.ndarray
    times: Optional[np.ndarray]
    frame_id: str
    source: str
    label: Optional[str]
    arrived: float
    stamp: Optional[float] = None
    derived_from: Optional[int] = None
    contacts: list = field(default_factory=list)
    labelled_at: Optional[float] = None
    plan: Optional[np.ndarray] = None
    plan_times: Optional[np.ndarray] = None
    note: str = ""
    orientations: Optional[np.ndarray] = None

    def as_training_demo(self, with_orientations=True):
        """Return the demonstration in the form :meth:`PNDMP.fit` takes.

        ``(times, points, orientations)`` when it was recorded with orientations (and
        ``with_orientations``), else ``(times, points)``, or the points without times.
        """
        if self.times is None:
            return self.points
        if with_orientations and self.orientations is not None:
            return (self.times, self.points, self.orientations)
        return (self.times, self.points)

    def to_json(self):
        """Return a JSON-able dict (the export format, one per line)."""
        return {
            "id": self.id, "arrived": self.arrived, "source": self.source, "label": self.label,
            "labelled_at": self.labelled_at, "frame_id": self.frame_id, "stamp": self.stamp,
            "points": self.points.tolist(),
            "times": None if self.times is None else self.times.tolist(),
            "derived_from": self.derived_from, "contacts": self.contacts,
            "plan": None if self.plan is None else self.plan.tolist(),
            "plan_times": None if self.plan_times is None else self.plan_times.tolist(),
            "note": self.note,
            "orientations": None if self.orientations is None else self.orientations.tolist(),
        }


@dataclass
class ModelRecord:
    """A model trained from the store: its file and the demonstrations it was fitted on."""

    id: int
    created: float
    path: str
    positive_ids: list
    negative_ids: list
    note: str = ""


def _check_label(label, allow_none=True):
    if label is None and allow_none:
        return None
    if label not in LABELS:
        raise ValueError(f"label must be one of {', '.join(map(repr, LABELS))} or None, "
                         f"got {label!r}.")
    return label


def _check_source(source):
    if source not in SOURCES:
        raise ValueError(f"source must be one of {', '.join(map(repr, SOURCES))}, got "
                         f"{source!r}.")
    return source


def _as_points(points):
    arr = np.array(points, dtype=np.float64, copy=True)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ValueError(f"points must be a 2-D array with at least one row, got shape "
                         f"{arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise ValueError("points must contain only finite values, got NaN or inf.")
    return np.ascontiguousarray(arr)


def _as_times(times, n):
    if times is None:
        return None
    arr = np.array(times, dtype=np.float64, copy=True)
    if arr.shape != (n,):
        raise ValueError(f"times must have shape ({n},), got {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise ValueError("times must contain only finite values, got NaN or inf.")
    return np.ascontiguousarray(arr)


def _contacts_json(contacts):
    out = []
    for c in contacts or ():
        if isinstance(c, dict):
            index, point, normal, depth = c["index"], c["point"], c["normal"], c.get("depth", 0)
        else:
            index, point, normal, depth = c.index, c.point, c.normal, c.depth
        out.append({"index": int(index), "point": [float(v) for v in point],
                    "normal": [float(v) for v in normal], "depth": float(depth)})
    return json.dumps(out)


class DemoStore:
    """SQLite (WAL) store of demonstrations, labels and trained-model records.

    Thread-safe: one connection guarded by a lock; every write is one committed transaction.

    Parameters
    ----------
    path : str or path-like
        Database file; its folder is created if missing. Use :meth:`open_dir` to open
        ``data_dir/pndmp.db``.
    timeout : float, default=10.0
        Seconds to wait for another process's write lock.
    """

    def __init__(self, path, *, timeout=10.0):
        self.path = os.fspath(path)
        folder = os.path.dirname(os.path.abspath(self.path))
        os.makedirs(folder, exist_ok=True)
        self._lock = threading.RLock()
        self._closed = False
        self._conn = sqlite3.connect(self.path, timeout=timeout, isolation_level=None,
                                     check_same_thread=False)
        mode = self._conn.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            raise OSError(f"store journal mode must be wal, got {mode!r} for {self.path}.")
        # FULL: the WAL is fsynced at every commit, so an acknowledged write survives a
        # killed process and a power cut alike.
        self._conn.execute("PRAGMA synchronous=FULL")
        self._conn.execute("PRAGMA foreign_keys=ON")
        with self._transaction() as cur:
            for statement in _SCHEMA.strip().split(";"):
                if statement.strip():
                    cur.execute(statement)
            version = cur.execute("PRAGMA user_version").fetchone()[0]
            if version == 0:
                cur.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
            while 0 < version < SCHEMA_VERSION and version in _MIGRATIONS:
                cur.execute(_MIGRATIONS[version])
                version += 1
                cur.execute(f"PRAGMA user_version={version}")
                logger.info("store %s migrated to schema version %d", self.path, version)
            if version not in (0, SCHEMA_VERSION):
                raise OSError(f"store schema version must be {SCHEMA_VERSION}, got {version} "
                              f"in {self.path}.")

    @classmethod
    def open_dir(cls, data_dir, **kwargs):
        """Open (or create) ``data_dir/pndmp.db``; ``~`` is expanded."""
        data_dir = os.path.expanduser(os.fspath(data_dir))
        return cls(os.path.join(data_dir, DB_NAME), **kwargs)

    # ------------------------------------------------------------------ plumbing
    class _Tx:
        def __init__(self, store):
            self.store = store

        def __enter__(self):
            self.store._lock.acquire()
            try:
                self.cur = self.store._conn.cursor()
                self.cur.execute("BEGIN IMMEDIATE")
            except BaseException:
                self.store._lock.release()
                raise
            return self.cur

        def __exit__(self, exc_type, exc, tb):
            try:
                if exc_type is None:
                    self.cur.execute("COMMIT")
                else:
                    self.cur.execute("ROLLBACK")
            finally:
                self.cur.close()
                self.store._lock.release()
            return False

    def _transaction(self):
        return DemoStore._Tx(self)

    def close(self):
        """Checkpoint the WAL into the database file and close the connection.

        The data is already on disk (every write was committed); the checkpoint
        (``PRAGMA wal_checkpoint(TRUNCATE)``) moves it from ``pndmp.db-wal`` into ``pndmp.db``
        and empties the WAL, so the folder can be copied as one file. Closing twice is a no-op.
        """
        with self._lock:
            if self._closed:
                return
            try:
                self._conn.execute("PRAGMA wal_checkpoint(TRUNCATE)").fetchone()
            except sqlite3.OperationalError as exc:     # another process holds the database
                logger.warning("store %s: WAL checkpoint skipped: %s", self.path, exc)
            finally:
                self._conn.close()
                self._closed = True

    @property
    def closed(self):
        """Whether :meth:`close` has been called."""
        return self._closed

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    _COLUMNS = ("id, points, n_points, n_dims, times, frame_id, source, label, arrived, stamp, "
                "derived_from, contacts, labelled_at, plan_n, plan_points, plan_times, note, "
                "orientations")

    @staticmethod
    def _row(row):
        (id_, points, n, d, times, frame_id, source, label, arrived, stamp, derived_from,
         contacts, labelled_at, plan_n, plan_points, plan_times, note, orientations) = row
        pts = np.frombuffer(points, dtype="<f8").reshape(n, d).copy()
        tms = None if times is None else np.frombuffer(times, dtype="<f8").copy()
        plan = None if plan_points is None else (
            np.frombuffer(plan_points, dtype="<f8").reshape(plan_n, d).copy())
        ptimes = None if plan_times is None else np.frombuffer(plan_times, dtype="<f8").copy()
        return Demonstration(id=id_, points=pts, times=tms, frame_id=frame_id, source=source,
                             label=label, arrived=arrived, stamp=stamp,
                             derived_from=derived_from, contacts=json.loads(contacts),
                             labelled_at=labelled_at, plan=plan, plan_times=ptimes, note=note,
                             orientations=None if orientations is None else np.frombuffer(
                                 orientations, dtype="<f8").reshape(n, 4).copy())

    def _select(self, where="", params=(), order="id", limit=None):
        sql = f"SELECT {self._COLUMNS} FROM demonstrations"
        if where:
            sql += f" WHERE {where}"
        sql += f" ORDER BY {order}"
        if limit is not None:
            sql += f" LIMIT {int(limit)}"
        with self._lock:
            rows = self._conn.execute(sql, params).fetchall()
        return [self._row(r) for r in rows]

    # ------------------------------------------------------------------ writes
    def add(self, points, times=None, *, frame_id, source="operator", label=None, stamp=None,
            derived_from=None, contacts=(), arrived=None, note="", labelled_at=None, plan=None,
            plan_times=None, orientations=None):
        """Store one demonstration and return its id once it is committed.

        Parameters
        ----------
        points : array-like of shape (n_samples, n_dims)
            Positions; finite.
        times : array-like of shape (n_samples,) or None
            Times in seconds.
        frame_id : str
        source : {"operator", "rollout"}, default="operator"
        label : {"positive", "negative"} or None, default=None
        stamp : float or None
            Message header stamp, seconds.
        derived_from : int or None
            Rollout id a built negative comes from.
        contacts : sequence of Contact or dict
        arrived : float or None
            Arrival time (Unix seconds); None means now.
        plan : array-like of shape (n_plan, n_dims), optional
            For a rollout, the path it was asked to execute.
        plan_times : array-like of shape (n_plan,), optional
        orientations : array-like of shape (n_samples, 4), optional
            The tip's orientation at each sample, unit quaternions (x, y, z, w): a recorded
            demonstration's (``record_demonstration``).

        Returns
        -------
        int
        """
        pts = _as_points(points)
        tms = _as_times(times, len(pts))
        pln = None if plan is None else _as_points(plan)
        if pln is not None and pln.shape[1] != pts.shape[1]:
            raise ValueError(f"plan must have {pts.shape[1]} columns like points, got "
                             f"{pln.shape[1]}.")
        ptms = None if pln is None else _as_times(plan_times, len(pln))
        orn = None
        if orientations is not None:
            orn = np.array(orientations, dtype=np.float64, copy=True)
            if orn.shape != (len(pts), 4) or not np.all(np.isfinite(orn)):
                raise ValueError(f"orientations must be finite with shape ({len(pts)}, 4), "
                                 f"got {orn.shape}.")
            norms = np.linalg.norm(orn, axis=1)
            if np.any(np.abs(norms - 1.0) > 1e-6):
                raise ValueError("orientations must be unit quaternions (x, y, z, w), got "
                                 f"norms from {norms.min():.6g} to {norms.max():.6g}.")
        _check_source(source)
        _check_label(label)
        arrived = time.time() if arrived is None else float(arrived)
        if label is not None and labelled_at is None:
            labelled_at = arrived
        with self._transaction() as cur:
            cur.execute(
                "INSERT INTO demonstrations (arrived, source, label, labelled_at, frame_id, "
                "stamp, n_points, n_dims, points, times, derived_from, contacts, plan_n, "
                "plan_points, plan_times, note, orientations) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (arrived, source, label, labelled_at, str(frame_id),
                 None if stamp is None else float(stamp), pts.shape[0], pts.shape[1],
                 pts.astype("<f8").tobytes(),
                 None if tms is None else tms.astype("<f8").tobytes(),
                 derived_from, _contacts_json(contacts),
                 None if pln is None else pln.shape[0],
                 None if pln is None else pln.astype("<f8").tobytes(),
                 None if ptms is None else ptms.astype("<f8").tobytes(), str(note),
                 None if orn is None else orn.astype("<f8").tobytes()),
            )
            new_id = cur.lastrowid
        logger.debug("stored demonstration %d (%s, %d x %d)", new_id, source, *pts.shape)
        return new_id

    def set_label(self, demo_id, label):
        """Set (or clear, with None) the label of a demonstration; committed on return."""
        _check_label(label)
        with self._transaction() as cur:
            cur.execute("UPDATE demonstrations SET label = ?, labelled_at = ? WHERE id = ?",
                        (label, None if label is None else time.time(), int(demo_id)))
            if cur.rowcount != 1:
                raise KeyError(f"demonstration {demo_id} does not exist.")

    def label_latest_unlabelled(self, label, *, source="operator"):
        """Label the most recent unlabelled demonstration of ``source`` in one transaction.

        Returns
        -------
        int or None
            Its id, or None when there is nothing to label.
        """
        _check_label(label, allow_none=False)
        _check_source(source)
        with self._transaction() as cur:
            row = cur.execute(
                "SELECT id FROM demonstrations WHERE source = ? AND label IS NULL "
                "AND derived_from IS NULL ORDER BY id DESC LIMIT 1", (source,)).fetchone()
            if row is None:
                return None
            cur.execute("UPDATE demonstrations SET label = ?, labelled_at = ? WHERE id = ?",
                        (label, time.time(), row[0]))
        return row[0]

    def set_contacts(self, demo_id, contacts):
        """Replace the contacts of a rollout; committed on return."""
        with self._transaction() as cur:
            cur.execute("UPDATE demonstrations SET contacts = ? WHERE id = ?",
                        (_contacts_json(contacts), int(demo_id)))
            if cur.rowcount != 1:
                raise KeyError(f"demonstration {demo_id} does not exist.")

    def record_model(self, path, positive_ids, negative_ids, note=""):
        """Log a trained model and the demonstrations it was fitted on; returns its id."""
        with self._transaction() as cur:
            cur.execute("INSERT INTO models (created, path, positive_ids, negative_ids, note) "
                        "VALUES (?, ?, ?, ?, ?)",
                        (time.time(), os.fspath(path), json.dumps([int(i) for i in positive_ids]),
                         json.dumps([int(i) for i in negative_ids]), str(note)))
            return cur.lastrowid

    # ------------------------------------------------------------------ reads
    def get(self, demo_id):
        """Return the demonstration with id ``demo_id``; KeyError if there is none."""
        rows = self._select("id = ?", (int(demo_id),))
        if not rows:
            raise KeyError(f"demonstration {demo_id} does not exist.")
        return rows[0]

    def list(self, *, source=None, label="any"):
        """Demonstrations in order of arrival, optionally filtered.

        ``label="any"`` (default) keeps all, ``None`` only the unlabelled, or a label.
        """
        where, params = [], []
        if source is not None:
            _check_source(source)
            where.append("source = ?")
            params.append(source)
        if label is None:
            where.append("label IS NULL")
        elif label != "any":
            _check_label(label, allow_none=False)
            where.append("label = ?")
            params.append(label)
        return self._select(" AND ".join(where), tuple(params))

    def latest(self, *, source="rollout", raw_only=True):
        """Return the most recent demonstration of ``source`` (raw, not a built negative)."""
        where = "source = ?" + (" AND derived_from IS NULL" if raw_only else "")
        rows = self._select(where, (source,), order="id DESC", limit=1)
        return rows[0] if rows else None

    def find_by_stamp(self, stamp, *, source="rollout", tol=1e-9):
        """Return the most recent raw demonstration of ``source`` with header stamp ``stamp``."""
        rows = self._select("source = ? AND derived_from IS NULL AND stamp BETWEEN ? AND ?",
                            (source, float(stamp) - tol, float(stamp) + tol),
                            order="id DESC", limit=1)
        return rows[0] if rows else None

    def derived(self, demo_id):
        """Return the demonstrations built from demonstration ``demo_id``."""
        return self._select("derived_from = ?", (int(demo_id),))

    def labelled(self):
        """``(positives, negatives)``: lists of labelled demonstrations in order of arrival."""
        rows = self._select("label IS NOT NULL")
        return ([r for r in rows if r.label == "positive"],
                [r for r in rows if r.label == "negative"])

    def counts(self):
        """Numbers of demonstrations: total, per label and per source."""
        with self._lock:
            rows = self._conn.execute(
                "SELECT source, COALESCE(label, 'unlabelled'), COUNT(*) FROM demonstrations "
                "GROUP BY source, label").fetchall()
        out = {"total": 0, "positive": 0, "negative": 0, "unlabelled": 0, "operator": 0,
               "rollout": 0}
        for source, label, n in rows:
            out["total"] += n
            out[label] += n
            out[source] += n
        return out

    def latest_model(self):
        """Return the most recent :class:`ModelRecord`, or None."""
        with self._lock:
            row = self._conn.execute(
                "SELECT id, created, path, positive_ids, negative_ids, note FROM models "
                "ORDER BY id DESC LIMIT 1").fetchone()
        if row is None:
            return None
        return ModelRecord(id=row[0], created=row[1], path=row[2],
                           positive_ids=json.loads(row[3]), negative_ids=json.loads(row[4]),
                           note=row[5])

    # ------------------------------------------------------------------ export / import
    def export_jsonl(self, fh):
        """Write every demonstration as one JSON object per line; returns the count."""
        n = 0
        for demo in self.list():
            fh.write(json.dumps(demo.to_json()) + "\n")
            n += 1
        return n

    def import_jsonl(self, fh):
        """Add the demonstrations of an export (new ids; ``derived_from`` remapped).

        Returns
        -------
        list of int
            The new ids, in file order.
        """
        id_map, new_ids = {}, []
        for lineno, line in enumerate(fh, start=1):
            if not line.strip():
                continue
            try:
                d = json.loads(line)
                derived = d.get("derived_from")
                new_id = self.add(
                    d["points"], d.get("times"), frame_id=d["frame_id"],
                    source=d.get("source", "operator"), label=d.get("label"),
                    stamp=d.get("stamp"), derived_from=id_map.get(derived),
                    contacts=d.get("contacts", ()), arrived=d.get("arrived"),
                    note=d.get("note", ""), labelled_at=d.get("labelled_at"),
                    plan=d.get("plan"), plan_times=d.get("plan_times"),
                    orientations=d.get("orientations"))
            except (KeyError, TypeError, ValueError, json.JSONDecodeError) as exc:
                raise ValueError(f"import line {lineno} must be a demonstration, got an "
                                 f"error: {exc}") from None
            if "id" in d:
                id_map[d["id"]] = new_id
            new_ids.append(new_id)
        return new_ids
