"""Value objects of the DAgger loop: contacts, outcomes, records and the Executor protocol."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional, Protocol, runtime_checkable

import numpy as np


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
    """Per-iteration report of :func:`dagger` (docs/method.md, section 7.1).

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
    query_lambda : float or None
        The query lambda the trajectory was generated with, as resolved (the model's own
        when ``negative_weight`` is None); with ``negative="target"`` the line search's choice.
    shape_to_p0 : float
        RMSE to the lambda = 0 plan outside every failure window so far (``nan`` when the
        loop does not compute it).
    refit_time : float
        Seconds (wall) spent refitting after this rollout, the guard's line search included
        (0 when it was the last one).
    refit_cpu_time : float
        The same in CPU seconds of this process (``time.process_time``).
    line_search : object or None
        The guard's :class:`~pndmp_core.dagger.LineSearchResult` that chose the NEXT query.
    n_regions : int
        Failure regions after this iteration (target loop; 0 otherwise).
    shape_bound : float
        Target loop: the shape bound (position units) under which this plan's lambda was
        chosen, widened or not (the base bound for the first plan; ``nan`` otherwise).
    limited_by : str
        Target loop: what limited the step to this plan (the guard's ``limited_by``:
        "none", "bound" or "response"); "first" for the first plan, "kept" when the lambda
        was kept (no guard, or a failure without contacts); "" for the other modes.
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
    query_lambda: Optional[float] = None
    shape_to_p0: float = float("nan")
    refit_time: float = 0.0
    refit_cpu_time: float = 0.0
    line_search: Any = None
    n_regions: int = 0
    shape_bound: float = float("nan")
    limited_by: str = ""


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
        With ``negative="target"`` each one replaced the previous one in the model.
    targets : TargetNegatives or None
        The target loop's state (regions, p0), None for the other negatives.
    model_changes : dict
        ``{parameter: (before, after)}`` of the model parameters the target loop set before
        refitting (``TargetLoopSettings.model_params()``); empty when none changed.
    """

    success: bool
    n_iter: int
    status: str
    iterations: list
    model: Any
    negatives: list = field(default_factory=list)
    targets: Any = None
    model_changes: dict = field(default_factory=dict)
