"""Pieces shared by the simulated demos: the finishing executor, records, progress lines."""
from __future__ import annotations

import numpy as np

from .._bridge import PandaExecutor
from ..experts import _min_jerk


SAFETY_MARGIN = 0.003     # m: required clearance of kinematic checks (physics tracks to ~1 mm)
N_FINISH = 25             # samples of the straight finishing segment


class _Plan:
    """A trajectory-like object (``t``, ``position``)."""

    def __init__(self, t, position):
        self.t = np.asarray(t, float)
        self.position = np.asarray(position, float)


def _with_finish(t, positions, goal, n=N_FINISH, duration=0.5):
    """Append a minimum-jerk straight segment from the last sample to ``goal``."""
    u = _min_jerk(np.linspace(0.0, 1.0, n + 1)[1:])
    seg = positions[-1] + (np.asarray(goal, float) - positions[-1]) * u[:, None]
    dt = duration / n
    return (np.concatenate([t, t[-1] + dt * np.arange(1, n + 1)]),
            np.vstack([positions, seg]))


class _FinishingExecutor(PandaExecutor):
    """``PandaExecutor`` that plays the plan plus a finishing segment to the planned goal."""

    def __init__(self, bridge, goal_world, **kw):
        super().__init__(bridge, **kw)
        self.goal_world = np.asarray(goal_world, float)

    def execute(self, trajectory):
        plan = np.asarray(trajectory.position, float)
        n = plan.shape[0]
        world = plan if self.frame is None else self.frame.to_world(plan)
        t_all, w_all = _with_finish(np.asarray(trajectory.t, float), world, self.goal_world)
        full = _Plan(t_all, w_all if self.frame is None else self.frame.to_task(w_all))
        out = super().execute(full)
        # Back to the plan's samples: contacts on the finish are the plan's last sample's.
        for c in out.contacts:
            c.index = min(c.index, n - 1)
        out.info["finish_executed"] = out.executed_path.shape[0] > n
        out.executed_path = out.executed_path[:n]
        out.times = out.times[:n]
        if out.negative is not None:
            out.negative = out.negative[:n]
        return out


def _record(r, frame):
    o = r.outcome
    world = frame.to_world(np.asarray(r.trajectory.position))
    first = None if r.first_contact is None else frame.to_world(r.first_contact).tolist()
    return {"iteration": r.iteration, "success": r.success, "min_clearance": r.min_clearance,
            "n_contacts": len(o.contacts), "max_deficit": o.info.get("max_depth", 0.0),
            "first_contact": first,
            "contact_links": sorted(set(o.info.get("contact_links", []))),
            "contact_obstacles": sorted(set(o.info.get("contact_obstacles", []))),
            "shape_rmse": r.shape_rmse, "wall_time": r.wall_time,
            "refit_time": r.refit_time, "refit_cpu_time": r.refit_cpu_time,
            "shape_to_p0": r.shape_to_p0,
            "negative_weight": r.negative_weight, "query_lambda": r.query_lambda,
            "path": world}


def _progress_printer(name, stream):
    def cb(r):
        if stream is None:
            return
        msg = (f"[{name}] iteration {r.iteration}: "
               f"{'success' if r.success else 'collision'}  "
               f"min clearance {1e3 * r.min_clearance:6.2f} mm  "
               f"contacts {len(r.outcome.contacts):3d}  shape rmse {1e3 * r.shape_rmse:5.1f} mm"
               f"  lambda {r.query_lambda if r.query_lambda is not None else float('nan'):4.2f}"
               f"  {r.wall_time:5.2f} s (refit {r.refit_time:4.2f} s)")
        print(msg, file=stream, flush=True)
    return cb


def _run_phase(model, frame, start, goal, executor, max_iter, negative_weight, positives,
               progress, **dagger_kwargs):
    """:func:`pndmp_core.dagger.dagger` in ``frame``; ``dagger_kwargs`` pass through.

    ``negative_weight=0.0`` is the GMR-DMP baseline: unless a ``negative`` is given it runs the
    informative loop, whose query lambda stays at 0 (the target loop's line search would
    change it).
    """
    from pndmp_core.dagger import dagger
    if negative_weight == 0.0:
        dagger_kwargs.setdefault("negative", "informative")
    return dagger(model, frame.to_task(start), frame.to_task(goal), executor,
                  max_iter=max_iter, negative_weight=negative_weight,
                  positives_for_shape=positives, progress=progress, **dagger_kwargs)


def _run_baseline(model, frame, start, goal, executor, positives, name, stream):
    """The lambda = 0 baseline: its plan, executed once.

    A lambda = 0 plan ignores the negatives (they carry weight 0 at lambda = 0), so every
    further DAgger iteration would execute this same plan: ``repeats`` says so, ``n_iter`` is 1
    and a line on ``stream`` (after the iteration's progress line) says it too.

    Returns
    -------
    dict
        ``status`` ("success" or "collision"), ``success``, ``n_iter`` (1), ``repeats``
        (True), ``iterations`` (one :func:`_record`).
    """
    res = _run_phase(model, frame, start, goal, executor, 1, 0.0, positives,
                     _progress_printer(name, stream), negative="informative")
    rec = res.iterations[0]
    if stream is not None:
        print(f"[{name}] the plan repeats at every iteration (a lambda = 0 plan does not "
              "change when negatives are added): executed once", file=stream, flush=True)
    return {"status": "success" if rec.success else "collision", "success": rec.success,
            "n_iter": 1, "repeats": True, "iterations": [_record(rec, frame)]}
