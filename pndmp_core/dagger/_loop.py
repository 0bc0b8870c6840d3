"""The DAgger loop with PNDMP and its shape guard (spec section 7)."""
from __future__ import annotations

import logging
import numbers
import time

import numpy as np

from ..demonstration import demo_positions, resample_path
from ..validation import check_array, check_option, check_scalar
from ._negatives import informative_negative
from ._types import DaggerResult, IterationRecord

logger = logging.getLogger("pndmp_core.dagger")


# --------------------------------------------------------------------------- shape guard

def shape_rmse(path, positives):
    """RMSE from ``path`` to the nearest positive demonstration.

    Both are resampled to the same number of points uniformly in normalised time (linear
    interpolation), so demonstrations of different lengths compare; no alignment of start or
    goal is made (a request with a new start/goal carries that offset into the RMSE).

    Parameters
    ----------
    path : array-like of shape (n, n_dims)
    positives : sequence of demos, each (M, n_dims) or (times (M,), positions (M, n_dims))

    Returns
    -------
    float
        ``min_p sqrt(mean_i ||path_i - p_i||^2)``, position units; ``nan`` without positives.
    """
    path = check_array(path, "path", ndim=2, min_rows=2)
    best = np.inf
    for demo in positives:
        pos = resample_path(demo_positions(demo), path.shape[0])
        best = min(best, float(np.sqrt(np.mean(np.sum((path - pos) ** 2, axis=1)))))
    return float("nan") if best == np.inf else best


# --------------------------------------------------------------------------- the loop

def _max_depth(contacts):
    return max((float(c.depth) for c in contacts), default=0.0)


def dagger(model, start, goal, executor, *, duration=None, max_iter=8, negative_weight=None,
           shape_bound=None, lambda_step=None, lambda_max=None, positives_for_shape=None,
           n_points=None, negative="informative", progress=None):
    """Run the DAgger loop of spec section 7 on a fitted PNDMP model.

    Every iteration: generate a trajectory for (``start``, ``goal``), execute it, record
    success, first contact, minimum clearance, RMSE to the nearest positive demonstration and
    wall time; stop on success; otherwise add the informative negative (the executor's
    ``Outcome.negative``, else :func:`informative_negative` of its contacts, else the executed
    path extended by the plan) with the trajectory's own times, cut at
    ``trajectory.end_index`` (x = 1; a settling tail is executed but not learned), and refit with
    ``model.partial_fit(negatives=[...])`` (warm-started).

    Parameters
    ----------
    model : PNDMP
        A fitted model; it is refitted in place and returned in the result.
    start, goal : array-like of shape (n_dims,)
        The task.
    executor : Executor
    duration : float, optional
        Duration of the generated trajectories in seconds (None: the model's default).
    max_iter : int, default=8
        Maximum number of executed rollouts.
    negative_weight : float, optional
        Query lambda for ``generate`` (None: the model's training value).
    shape_bound : float, optional
        Largest accepted RMSE to the nearest positive (position units); the loop ends with
        status "failed_shape" when a trajectory exceeds it. None: no bound (shape reported
        only). Needs ``positives_for_shape``.
    lambda_step : float, optional
        Policy: when the new plan moved less (max pointwise distance to the previous failed
        plan) than the previous failure's deepest contact, raise the query lambda by this step
        (extrapolation, spec 6), up to ``lambda_max``. None: never raise.
    lambda_max : float, optional
        Cap of the raised query lambda (None: no cap beyond the model's own).
    positives_for_shape : sequence of demos, optional
        Positive demonstrations for the shape RMSE.
    n_points : int, optional
        Number of trajectory points passed to ``generate``.
    negative : {"informative", "executed"}, default="informative"
        Which negative a failure adds: the informative one (the executor's, else built from
        its contacts), or the path as executed extended by the plan (spec 7's measurement:
        a negative equal to the model's own output barely moves it).
    progress : callable, optional
        Called with each :class:`IterationRecord` as it completes.

    Returns
    -------
    DaggerResult
    """
    check_scalar(max_iter, "max_iter", kind=numbers.Integral, low=1)
    check_scalar(shape_bound, "shape_bound", low=0.0, low_closed=False, allow_none=True)
    check_scalar(lambda_step, "lambda_step", low=0.0, low_closed=False, allow_none=True)
    check_option(negative, "negative", ("informative", "executed"))
    if shape_bound is not None and positives_for_shape is None:
        raise ValueError("positives_for_shape must be given when shape_bound is set, got None.")
    positives = list(positives_for_shape) if positives_for_shape is not None else []
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    query = negative_weight
    records, negatives = [], []
    previous_plan, previous_depth = None, 0.0
    status = "max_iter"
    for it in range(1, max_iter + 1):
        t0 = time.perf_counter()
        traj = model.generate(start, goal, duration=duration, n_points=n_points,
                              negative_weight=query)
        plan = np.asarray(traj.position, dtype=float)
        if (lambda_step is not None and previous_plan is not None
                and previous_plan.shape == plan.shape
                and np.max(np.linalg.norm(plan - previous_plan, axis=1)) < previous_depth):
            base = query if query is not None else float(getattr(model, "negative_weight", 0.0))
            new = base + lambda_step
            if lambda_max is not None:
                new = min(new, float(lambda_max))
            if new > base:
                logger.info("dagger: plan moved less than the last depth; lambda %s -> %s",
                            base, new)
                query = new
                traj = model.generate(start, goal, duration=duration, n_points=n_points,
                                      negative_weight=query)
                plan = np.asarray(traj.position, dtype=float)
        outcome = executor.execute(traj)
        # samples past x = 1 (a settling tail, ``Trajectory.end_index``) are executed but not
        # part of the shape: the negative is extracted over the plan's own duration
        end = int(getattr(traj, "end_index", -1))
        end = len(plan) if end < 0 else end + 1
        rmse = shape_rmse(plan[:end], positives) if positives else float("nan")
        shape_ok = shape_bound is None or rmse <= shape_bound
        done = outcome.success or not shape_ok or it == max_iter
        if not done:
            if negative == "executed":
                neg = plan.copy()
                neg[: len(outcome.executed_path)] = outcome.executed_path
            elif outcome.negative is not None:
                neg = np.asarray(outcome.negative, dtype=float)
            elif outcome.contacts:
                neg = informative_negative(plan, outcome.contacts,
                                           executed=outcome.executed_path)
            else:
                neg = plan.copy()
                neg[: len(outcome.executed_path)] = outcome.executed_path
            # the planned goal, not the point where the nominal plan ended (y(x=1) != g)
            negatives.append({"times": np.asarray(traj.t, dtype=float)[:end].copy(),
                              "positions": neg[:end], "start": start, "goal": goal})
            model.partial_fit(negatives=[negatives[-1]])
            previous_plan, previous_depth = plan, _max_depth(outcome.contacts)
        record = IterationRecord(
            iteration=it, success=bool(outcome.success), first_contact=outcome.first_contact,
            min_clearance=float(outcome.min_clearance), shape_rmse=rmse,
            wall_time=time.perf_counter() - t0, trajectory=traj, negative_weight=query,
            outcome=outcome)
        records.append(record)
        logger.info("dagger iteration %d: success=%s min_clearance=%.4g shape_rmse=%.4g",
                    it, outcome.success, outcome.min_clearance, rmse)
        if progress is not None:
            progress(record)
        if not shape_ok:
            status = "failed_shape"
            break
        if outcome.success:
            status = "success"
            break
    return DaggerResult(success=status == "success", n_iter=len(records), status=status,
                        iterations=records, model=model, negatives=negatives)
