"""DAgger with PNDMP: execute, collect an informative negative, refit (docs/method.md, section 7).

For a task (y0, g) in an environment with an obstacle the model does not know::

    traj    <- model.generate(y0, g, lambda)
    outcome <- executor.execute(traj)          # simulator: collision check; robot: operator
    if outcome.success: stop
    negative <- outcome.negative, or informative_negative(traj, outcome.contacts), or the path
    model.partial_fit(negatives=[negative])     # warm-started refit

Why an *informative* negative: a negative equal to the model's own output sits on the mixture
mean, and the signed mean update ``sum_j eta_jk (v_j - mu_k)`` is then zero or nearly so; the
loop repeats the same failure (docs/method.md, section 7.2). A negative must say
where the failure is, so the rollout is displaced *into* the obstacle along the contact normal,
smoothly over a wide window around the contact, and PNEM pushes the model the other way.

The default, ``dagger(..., negative="target")``, is the loop that converges (docs/method.md,
section 7.4): target negatives relative to the lambda = 0 plan ``p0``, an integral update of
the target per failure region (:class:`TargetNegatives`), one negative that replaces the last
(``PNDMP.partial_fit(replace_negatives=True)``), contact normals projected across the path,
force-domain bumps whose DMP response is the wanted offset, and a line search on the query
lambda against the contacts kept as constraints with a shape bound relative to ``p0``
(:func:`guard_line_search`). ``negative="informative"`` is the loop above, kept as the
measured alternative. The target loop's settings are one validated object,
:class:`TargetLoopSettings`; each negative mode is a strategy (:class:`TargetStrategy`,
:class:`InformativeStrategy`) driven by the short loop of :func:`dagger`.

The :class:`Executor` protocol is what a simulator (``pndmp_sim_bridge.PandaExecutor``), a ROS
operator, or the 2-D :class:`CircleObstacleExecutor` here implement.

References
----------
Positive and negative demonstrations-based dynamic motion primitive, Int. J. Advanced Robotic
Systems, 2023, doi:10.1177/17298806231152997.
"""
from ._guard import (Constraints, GuardStep, LineSearchResult, default_lambda_grid,
                     demos_spread, guard_line_search, lambda_line_search, search_grid)
from ._loop import dagger, shape_rmse
from ._settings import LEGACY_KEYWORDS, TargetLoopSettings, settings_fields
from ._strategies import InformativeStrategy, TargetStrategy, target_failure
from ._negatives import informative_negative
from ._targets import (FailureRegion, TargetNegatives, bump_response, force_bump,
                       project_normals, response_coefficient, response_efficiency,
                       target_negatives_for)
from ._transfer import StoredContacts, constraints_for_plan
from ._types import Contact, DaggerResult, Executor, IterationRecord, Outcome

__all__ = [
    "StoredContacts",
    "constraints_for_plan",
    "Contact",
    "Outcome",
    "Executor",
    "IterationRecord",
    "DaggerResult",
    "informative_negative",
    "shape_rmse",
    "dagger",
    "TargetLoopSettings",
    "settings_fields",
    "LEGACY_KEYWORDS",
    "InformativeStrategy",
    "TargetStrategy",
    "target_failure",
    "GuardStep",
    "guard_line_search",
    "search_grid",
    "TargetNegatives",
    "FailureRegion",
    "project_normals",
    "force_bump",
    "bump_response",
    "response_efficiency",
    "response_coefficient",
    "target_negatives_for",
    "Constraints",
    "LineSearchResult",
    "lambda_line_search",
    "default_lambda_grid",
    "demos_spread",
]
