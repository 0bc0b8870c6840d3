"""Publish off the calling thread, newest value only.

The trajectory server publishes every plan it serves on ``planned_path`` for RViz. Serialising
a 400-pose Path costs as much as building it, so the plan service hands the Path to a
:class:`LatestPublisher` and answers at once; the publisher's thread sends it afterwards. A
display only needs the newest plan: a value that is still waiting when a newer one comes is
replaced, never queued. With ``wanted`` (e.g. "has the topic a subscriber?") a value nobody
wants is held instead of published, and :meth:`republish` sends the newest one when someone
comes (the node calls it from the publisher's matched event): no serialisation competes with
the service while RViz is closed, and RViz still gets the newest plan when it opens.
"""
from __future__ import annotations

import logging
import threading

__all__ = ["LatestPublisher"]

_log = logging.getLogger(__name__)


class LatestPublisher:
    """Calls ``publish(value)`` on its own thread with the newest value submitted.

    Parameters
    ----------
    publish : callable
        ``publish(value)``; an exception it raises is logged (as a warning) and dropped.
    name : str, default="latest-publisher"
        Name of the thread.
    log : logger-like, optional
        Gets ``warning`` with a formatted string.
    wanted : callable or None, default=None
        ``wanted() -> bool``, asked before each publish; False holds the value (it is kept as
        :attr:`latest` for :meth:`republish`). None publishes everything.
    """

    def __init__(self, publish, *, name="latest-publisher", log=None, wanted=None):
        self._publish = publish
        self._wanted = wanted
        self.latest = None          # the newest value submitted
        self.log = log if log is not None else _log
        self._cond = threading.Condition()
        self._pending = None
        self._has_pending = False
        self._busy = False
        self._closed = False
        self.published = 0          # values handed to ``publish``
        self.dropped = 0            # values replaced by a newer one before being published
        self.held = 0               # values not published because ``wanted()`` said False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, value):
        """Publish ``value`` soon (replacing a value that is still waiting)."""
        with self._cond:
            if self._closed:
                return
            if self._has_pending:
                self.dropped += 1
            self.latest = value
            self._pending, self._has_pending = value, True
            self._cond.notify()

    def republish(self):
        """Publish the newest value again (now wanted, e.g. a subscriber came); no-op if none."""
        with self._cond:
            if self._closed or self.latest is None or self._has_pending:
                return
            self._pending, self._has_pending = self.latest, True
            self._cond.notify()

    def flush(self, timeout=None):
        """Wait until every submitted value is published or dropped; False on timeout."""
        with self._cond:
            return self._cond.wait_for(lambda: not self._has_pending and not self._busy,
                                       timeout=timeout)

    def close(self, timeout=1.0):
        """Publish what is waiting, then stop the thread (waiting at most ``timeout`` s)."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        self._thread.join(timeout=timeout)

    def _run(self):
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._has_pending or self._closed)
                if not self._has_pending:
                    return
                value, self._pending, self._has_pending = self._pending, None, False
                self._busy = True
            try:
                if self._wanted is not None and not self._wanted():
                    self.held += 1
                else:
                    self._publish(value)
                    self.published += 1
            except Exception as exc:  # noqa: BLE001 - a display topic must not stop serving
                self.log.warning(f"publish failed, value dropped: {exc!r}")
            finally:
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()
