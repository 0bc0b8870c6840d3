"""DAgger with PNDMP: execute, collect an informative negative, refit (spec section 7).

For a task (y0, g) in an environment with an obstacle the model does not know::

    traj    <- model.generate(y0, g, lambda)
    outcome <- executor.execute(traj)          # simulator: collision check; robot: operator
    if outcome.success: stop
    negative <- outcome.negative, or informative_negative(traj, outcome.contacts), or the path
    model.partial_fit(negatives=[negative])     # warm-started refit

Why an *informative* negative: a negative equal to the model's own output sits on the mixture
mean, and the signed mean update ``sum_j eta_jk (v_j - mu_k)`` is then zero or nearly so; the
loop repeats the same failure (spec 7, prototype: 0 of 8 cases cleared). A negative must say
where the failure is, so the rollout is displaced *into* the obstacle along the contact normal,
smoothly over a wide window around the contact, and PNEM pushes the model the other way.

The :class:`Executor` protocol is what a simulator (``pndmp_sim_bridge.PandaExecutor``), a ROS
operator, or the 2-D :class:`CircleObstacleExecutor` here implement.

References
----------
Positive and negative demonstrations-based dynamic motion primitive, Int. J. Advanced Robotic
Systems, 2023, doi:10.1177/17298806231152997.
"""
from __future__ import annotations

import logging
import numbers
import time
from dataclasses import dataclass, field
from typing import Any, Optional, Protocol, runtime_checkable

import numpy as np

from ._validation import check_array, check_option, check_scalar
from .demonstration import demo_positions, resample_path

__all__ = [
    "Contact",
    "Outcome",
    "Executor",
    "IterationRecord",
    "DaggerResult",
    "CircleObstacleExecutor",
    "informative_negative",
    "shape_rmse",
    "dagger",
]

logger = logging.getLogger(__name__)


# --------------------------------------------------------------------------- value objects

@dataclass
class Contact:
    """One contact of the robot with the environment during a rollout.

    Attributes
    ----------
    index : int
        Waypoint index in the executed/planned path.
    point : ndarray of shape (n_dims,)
        Contact point on the robot side, in the task frame.
    normal : ndarray of shape (n_dims,)
        Unit vector pointing FROM the robot INTO the obstacle.
    depth : float
        Penetration depth or clearance deficit (>= 0), in the units of the positions.
    """

    index: int
    point: np.ndarray
    normal: np.ndarray
    depth: float


@dataclass
class Outcome:
    """What an executor reports for one rollout.

    Attributes
    ----------
    success : bool
        True when the rollout met the task (no collision, operator accepted).
    executed_path : ndarray of shape (n, n_dims)
        The path as executed; may be cut short by a collision (n <= n_plan).
    times : ndarray of shape (n,)
        Times of ``executed_path``, in seconds.
    contacts : list of Contact
        Empty when nothing was hit.
    min_clearance : float
        Signed smallest clearance to the obstacles over the rollout (negative = penetration),
        in position units; ``nan`` when the executor cannot measure it (an operator).
    negative : ndarray of shape (n_plan, n_dims) or None
        The informative negative the executor implies, if it built one.
    info : dict
        Anything else (executor specific).
    """

    success: bool
    executed_path: np.ndarray
    times: np.ndarray
    contacts: list = field(default_factory=list)
    min_clearance: float = float("nan")
    negative: Optional[np.ndarray] = None
    info: dict = field(default_factory=dict)

    @property
    def first_contact(self):
        """Point of the earliest contact (by waypoint index), or None."""
        if not self.contacts:
            return None
        return np.asarray(min(self.contacts, key=lambda c: c.index).point, dtype=float)


@runtime_checkable
class Executor(Protocol):
    """Anything that runs a planned trajectory and says how it went."""

    def execute(self, trajectory) -> Outcome:
        """Run ``trajectory`` (with ``.t`` (n,) and ``.position`` (n, n_dims))."""
        ...  # pragma: no cover


@dataclass
class IterationRecord:
    """Per-iteration report of :func:`dagger` (spec 7: what to report every iteration).

    Attributes
    ----------
    iteration : int
        1-based iteration number.
    success : bool
        The executor's verdict.
    first_contact : ndarray of shape (n_dims,) or None
        Earliest contact point.
    min_clearance : float
        Signed smallest clearance, position units.
    shape_rmse : float
        RMSE to the nearest positive demonstration (``nan`` without positives).
    wall_time : float
        Seconds spent in this iteration (generate + execute + refit).
    trajectory : object
        The planned ``Trajectory``.
    negative_weight : float or None
        The lambda the trajectory was generated with (None: the model's own).
    outcome : Outcome
        The executor's full report.
    """

    iteration: int
    success: bool
    first_contact: Optional[np.ndarray]
    min_clearance: float
    shape_rmse: float
    wall_time: float
    trajectory: Any
    negative_weight: Optional[float] = None
    outcome: Optional[Outcome] = None


@dataclass
class DaggerResult:
    """Result of :func:`dagger`.

    Attributes
    ----------
    success : bool
        True when a rollout succeeded with its shape within the bound.
    n_iter : int
        Number of executed rollouts.
    status : {"success", "failed_shape", "max_iter"}
        Why the loop ended.
    iterations : list of IterationRecord
    model : PNDMP
        The (refitted) model; the same object that was passed in.
    negatives : list of dict
        The negatives added by the loop, in the order they were added, as demonstration
        mappings ``{"times", "positions", "start", "goal"}`` (the planned start and goal).
    """

    success: bool
    n_iter: int
    status: str
    iterations: list
    model: Any
    negatives: list = field(default_factory=list)


# --------------------------------------------------------------------------- negatives

def _raised_cosine(offsets, half_width):
    """Raised-cosine bump, 1 at offset 0, 0 at |offset| >= half_width (C1-smooth)."""
    u = np.clip(np.abs(offsets) / half_width, 0.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * u))


def informative_negative(planned, contacts, *, push=0.5, window=30, executed=None,
                         perpendicular=False):
    """Build the informative negative of a failed rollout (spec 7).

    The path (``executed`` extended by ``planned`` from where it was cut, or ``planned``) is
    displaced toward the failure, into the obstacle along each contact normal (or only its part
    across the path, see ``perpendicular``), by ``push``
    times the contact depth, smoothly over a raised-cosine window of half-width ``window``
    samples around each contact; far from every contact the path is unchanged. Around several
    contacts the displacement vectors are averaged with the depth-weighted window weights
    ``w_c(i) depth_c`` (the deepest contacts, where the failure is, dominate the grazing ones
    around them) and scaled by the envelope ``1 - prod_c (1 - w_c(i))`` (1 at every contact,
    smooth, in [0, 1]):

        negative_i = base_i + push * env_i * sum_c w_c(i) depth_c^2 n_c / sum_c w_c(i) depth_c.

    Parameters
    ----------
    planned : array-like of shape (n, n_dims)
        The planned path (the rollout's own plan).
    contacts : sequence of Contact
        Contacts of the rollout (indices into the path). Must not be empty.
    push : float, default=0.5
        Displacement as a fraction of each contact's depth (> 0). Measured on the obstacle2d
        cases (lambda = 0.6, no covariance cap, negatives with their planned goal) over
        K in {6, 8, 10} x window in {30, 50}: push 0.5 solved 15 of 24 case runs, push 1.0
        solved 8 of 24 (it clears the obstacle but breaks the shape bound more often).
    window : int, default=30
        Half-width of the smooth window in samples (>= 1); a narrow window puts the negative's
        forces out of every mixture component's reach (spec 7).
    executed : array-like of shape (n_exec, n_dims), optional
        The executed path when it differs from the plan (e.g. cut short at a collision); its
        samples replace the plan's first ``n_exec`` ones.
    perpendicular : bool, default=False
        Remove from each contact normal its component along the path (the unit tangent of
        the base path at the contact, central differences), so that a normal along the path
        displaces nothing: a displacement along the path only retimes it. Motivation: a
        kinematic rollout that passes *through* an obstacle (the Panda's fingers through a
        box in ``pndmp demo obstacle``) gets the penetration solver's exit direction, which
        near the faces the motion enters and leaves is along the motion (mean normal (0.46,
        0, -0.33) in the task frame, depths up to 55 mm for a 13 mm deficit); projected, every
        negative of that demo was displaced 8-9 mm straight into the box instead of up to
        15 mm along the track. Measured, it does not pay: that demo still fails (clearance
        -7 to -13 mm over 8 iterations, as without it), the obstacle2d experiment solves
        1 of 4 cases (informative) and 1 of 4 (density) against 3 and 4 of 4 with the normals
        as given, and the grasp demo's transfer clears at iteration 3 instead of 2. Hence
        off by default; kept as the measured variant.

    Returns
    -------
    negative : ndarray of shape (n, n_dims)
        A new array; the inputs are not modified.

    Raises
    ------
    ValueError
        For bad shapes, an empty contact list, or out-of-range parameters.
    """
    planned = check_array(planned, "planned", ndim=2, min_rows=2)
    n, n_dims = planned.shape
    check_scalar(push, "push", low=0.0, low_closed=False)
    check_scalar(window, "window", kind=numbers.Integral, low=1)
    contacts = list(contacts)
    if not contacts:
        raise ValueError("contacts must not be empty, got 0 contacts.")
    base = planned
    if executed is not None:
        executed = check_array(executed, "executed", ndim=2)
        if executed.shape[1] != n_dims or executed.shape[0] > n:
            raise ValueError(
                f"executed must have shape (n_exec <= {n}, {n_dims}), got {executed.shape}."
            )
        base = planned.copy()
        base[: executed.shape[0]] = executed
    index = np.array([c.index for c in contacts], dtype=float)
    if np.any(index < 0) or np.any(index >= n):
        raise ValueError(f"contact indices must be in [0, {n - 1}], got {index.tolist()}.")
    normals = np.array([np.asarray(c.normal, dtype=float) for c in contacts])
    if normals.shape != (len(contacts), n_dims):
        raise ValueError(
            f"contact normals must have shape ({n_dims},), got {normals.shape[1:]}."
        )
    norms = np.linalg.norm(normals, axis=1, keepdims=True)
    if np.any(norms <= 0):
        raise ValueError("contact normals must be non-zero vectors.")
    normals = normals / norms
    if perpendicular:
        tangent = np.gradient(base, axis=0)[index.astype(int)]
        tn = np.linalg.norm(tangent, axis=1, keepdims=True)
        tangent = np.divide(tangent, tn, out=np.zeros_like(tangent), where=tn > 0)
        normals = normals - np.sum(normals * tangent, axis=1, keepdims=True) * tangent
    depth = np.array([float(c.depth) for c in contacts])
    if np.any(depth < 0) or not np.all(np.isfinite(depth)):
        raise ValueError(f"contact depths must be finite and >= 0, got {depth.tolist()}.")
    # (n, n_contacts) window weights; the average is depth-weighted so that the deepest
    # contacts (where the failure is) set the displacement, not the grazing ones around them
    w = _raised_cosine(np.arange(n)[:, None] - index[None, :], float(window))
    wd = w * depth[None, :]
    total = wd.sum(axis=1)
    vec = (wd @ (depth[:, None] * normals)) / np.where(total > 0, total, 1.0)[:, None]
    envelope = 1.0 - np.prod(1.0 - w, axis=1)
    return base + push * envelope[:, None] * vec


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


# --------------------------------------------------------------------------- 2-D executor

class CircleObstacleExecutor:
    """Executor for point robots among circular (2-D) or spherical obstacles.

    Each segment of the planned path is checked against every obstacle (closest point on the
    segment, so a coarse path cannot tunnel through). A segment whose clearance
    ``|q - c| - radius - margin`` is negative is a contact: point ``q`` (the closest point of
    the path), normal from ``q`` to the centre, depth the clearance deficit.

    Parameters
    ----------
    centers : array-like of shape (n_obstacles, n_dims) or (n_dims,)
        Obstacle centres.
    radii : float or array-like of shape (n_obstacles,)
        Obstacle radii (> 0), position units.
    margin : float, default=0.0
        Required clearance (>= 0): the robot's radius plus a safety margin.
    stop_at_contact : bool, default=False
        Cut the executed path at the first contact (a robot that stops on collision).
    build_negative : bool, default=True
        Put :func:`informative_negative` of a failed rollout in ``Outcome.negative``.
    push, window : see :func:`informative_negative`.
    """

    def __init__(self, centers, radii, *, margin=0.0, stop_at_contact=False,
                 build_negative=True, push=0.5, window=30):
        centers = np.atleast_2d(np.asarray(centers, dtype=float))
        self.centers = check_array(centers, "centers", ndim=2)
        radii = np.broadcast_to(np.asarray(radii, dtype=float), (self.centers.shape[0],))
        if np.any(~np.isfinite(radii)) or np.any(radii <= 0):
            raise ValueError(f"radii must be finite and > 0, got {radii.tolist()}.")
        self.radii = radii.copy()
        self.margin = check_scalar(margin, "margin", low=0.0)
        self.stop_at_contact = bool(stop_at_contact)
        self.build_negative = bool(build_negative)
        self.push = check_scalar(push, "push", low=0.0, low_closed=False)
        self.window = check_scalar(window, "window", kind=numbers.Integral, low=1)

    def clearance(self, path):
        """Per-segment clearance and closest points.

        Parameters
        ----------
        path : array-like of shape (n, n_dims)

        Returns
        -------
        clearance : ndarray of shape (n - 1, n_obstacles)
            Signed clearance ``|q - c| - radius - margin`` of each segment.
        closest : ndarray of shape (n - 1, n_obstacles, n_dims)
            Closest point of each segment to each centre.
        """
        path = check_array(path, "path", ndim=2, min_rows=2)
        if path.shape[1] != self.centers.shape[1]:
            raise ValueError(
                f"path must have {self.centers.shape[1]} columns, got {path.shape[1]}."
            )
        a = path[:-1, None, :]
        ab = (path[1:] - path[:-1])[:, None, :]
        ac = self.centers[None, :, :] - a
        len2 = np.sum(ab * ab, axis=-1)
        u = np.clip(np.sum(ac * ab, axis=-1) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
        closest = a + u[..., None] * ab
        dist = np.linalg.norm(self.centers[None] - closest, axis=-1)
        return dist - self.radii[None, :] - self.margin, closest

    def execute(self, trajectory):
        """Check ``trajectory.position`` for collisions; see the class docstring."""
        planned = np.asarray(trajectory.position, dtype=float)
        times = np.asarray(trajectory.t, dtype=float)
        clear, closest = self.clearance(planned)
        seg_clear = clear.min(axis=1)
        seg_obst = clear.argmin(axis=1)
        bad = np.flatnonzero(seg_clear < 0)
        contacts = []
        for i in bad:  # one contact per colliding segment (few; not a hot path)
            k = seg_obst[i]
            q = closest[i, k]
            to_c = self.centers[k] - q
            nrm = np.linalg.norm(to_c)
            if nrm == 0:  # path through the exact centre: use the segment's normal
                d = planned[i + 1] - planned[i]
                to_c = np.zeros_like(d)
                to_c[:2] = [-d[1], d[0]] if d.size >= 2 else [1.0]
                nrm = np.linalg.norm(to_c)
            # index: the waypoint of the segment nearer to the contact point
            end = i + 1 if np.linalg.norm(q - planned[i + 1]) < np.linalg.norm(q - planned[i]) \
                else i
            contacts.append(Contact(index=int(end), point=q.copy(), normal=to_c / nrm,
                                    depth=float(-seg_clear[i])))
        success = not contacts
        executed = planned
        exec_times = times
        if contacts and self.stop_at_contact:
            cut = contacts[0].index + 1
            executed = planned[:cut]
            exec_times = times[:cut]
            contacts = [c for c in contacts if c.index < cut]
        negative = None
        if contacts and self.build_negative:
            negative = informative_negative(planned, contacts, push=self.push,
                                            window=self.window, executed=executed)
        return Outcome(success=success, executed_path=executed.copy(), times=exec_times.copy(),
                       contacts=contacts, min_clearance=float(seg_clear.min()),
                       negative=negative,
                       info={"n_colliding_segments": int(bad.size)})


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
