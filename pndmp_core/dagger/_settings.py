"""The target loop's settings in one validated object (docs/method.md, 7.4 and 7.5).

:class:`TargetLoopSettings` is a frozen dataclass: every field has its default, its unit and
its range in the field's ``metadata``, and ``__post_init__`` checks them, so a bad value fails
where it is made, with its name. The same object configures the core loop
(:func:`pndmp_core.dagger.dagger`), the ROS demo collector (one ROS parameter per field,
``target_<field>``, generated from :func:`settings_fields` by ``pndmp_ros.parameters``) and
the experiments. Units: "samples" are waypoints of the plan, "fraction of the spread" is a
fraction of the positives' RMSE about their pointwise mean
(:func:`~pndmp_core.dagger.demos_spread`), lengths are the plan's position units.
"""
from __future__ import annotations

import dataclasses
import numbers
import warnings
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

__all__ = ["TargetLoopSettings", "LEGACY_KEYWORDS", "settings_fields", "settings_from_legacy"]


def _grid():
    """0 to 0.19 by 0.01, then 0.2 to 2.0 by 0.05 (57 values; docs/method.md, 7.5)."""
    values = np.r_[np.arange(0.0, 0.2, 0.01), np.arange(0.2, 2.0 + 1e-9, 0.05)]
    return tuple(float(v) for v in np.unique(np.round(values, 10)))


def _f(default, doc, unit, low=None, high=None, *, low_closed=True, choices=None,
       ros_default=None, none_as=None, ros_unit=None):
    meta = dict(doc=doc, unit=unit, low=low, high=high, low_closed=low_closed,
                choices=choices, ros_default=ros_default, none_as=none_as,
                ros_unit=unit if ros_unit is None else ros_unit)
    if isinstance(default, tuple):
        return field(default_factory=lambda: default, metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class TargetLoopSettings:
    """Settings of the DAgger target loop and its shape guard (docs/method.md, 7.4-7.5).

    Every field is validated on construction (``TypeError`` for a wrong type, ``ValueError``
    for a value out of range, naming the field); ``dataclasses.replace(settings, push=1.0)``
    makes a changed copy. Units and ranges are in each field's ``metadata`` (see
    :func:`settings_fields`).

    Attributes
    ----------
    push : float, default=1.2
        Fraction of the clearance deficit: the informative displacement of a failed plan that
        the integral update accumulates.
    gain : float, default=0.6
        Integral gain of the target per failure region (``G <- G - gain E``), dimensionless.
    window : int, default=30
        Samples: half-width of a failure window (contacts' span +- window) and of the
        informative displacement.
    ramp : int, default=15
        Samples: raised-cosine ramp of the force-domain bump (60 before issue 17: the plans'
        detours were 2.8-3.0x the minimal detour there, 1.9-2.1x at 15 with ``need_factor``
        1.0; docs/decisions/dagger.md, "Narrower, lower detours").
    domain : {"force", "position"}, default="force"
        Target negatives as a force bump's DMP response, or as ``p0 - G / c``.
    direction : {"fixed", "per_failure"}, default="fixed"
        A region's away direction fixed at its first failure, or each failure's own normals.
    side_across : float, default=0.5
        Length of a unit contact normal's across-path part from which the contact says which
        side of the path the obstacle is on; a region with no such contact is *blind* (a path
        through a narrow box: every normal the nearest side face's, along the motion) and
        its guessed direction reverses at every further blind failure
        (:class:`~pndmp_core.dagger.TargetNegatives`). 0: every contact says it.
    deficit_floor : float, default=0.05
        Fraction of the spread: the least clearance deficit a failure is taken to have.
    margin : float, default=0.0
        Position units: clearance the negatives aim for beyond the reported deficit (the
        core loop's executors report their own margin; the ROS collector's rollouts report
        penetrations, so its parameter defaults to 3 mm).
    guard : bool, default=True
        Choose each next query lambda by the line search (False: keep the first one).
    shape_bound_fraction : float, default=0.5
        Fraction of the spread: the guard's bound on the RMSE to the lambda = 0 plan outside
        every failure window.
    shape_window : int, default=60
        Samples: half-width around the failure regions excluded from the shape bound; 0 means
        ``ramp`` in the force domain (the bump's support), ``window`` in the position domain.
        60 is the window of before issue 17 (when it was the ramp): a plan's offset reaches
        past the 15-sample bump (the DMP's response), and judging it there widened the bound
        and cleared 3 fewer deep boxes of 36.
    need_factor : float, default=1.0
        A constraint's need is its (scaled) contact depth times this (1.2 before issue 17:
        the plans overshot the clearance; same decision as ``ramp``).
    search_range : {"grid", "trained"}, default="grid"
        The guard searches the whole grid (extrapolated beyond the trained lambda path, up to
        the model's ``max_negative_weight``) or only up to the trained top.
    lambda_grid : tuple of float, default=0-0.19 by 0.01, then 0.2-2.0 by 0.05
        Candidate query lambdas, increasing.
    max_widenings : int, default=4
        Clearance before shape: when no lambda within the bound meets the stored contacts,
        the bound widens as far as the least-shape lambda that does needs, up to
        ``bound * bound_growth ** max_widenings`` (0: a fixed bound).
    bound_growth : float, default=2.0
        Factor of one widening of the shape bound (> 1).
    widening : {"clearance", "fallback"}, default="clearance"
        Clearance before shape: widen whenever no lambda within the bound meets the stored
        contacts, as far as the smallest feasible lambda needs, else take the most slack
        within the widest bound; "fallback": the rule of before, a widening only instead of
        falling back to lambda = 0 (docs/decisions/dagger.md).
    trust_region : float or None, default=None
        The model's ``trust_region`` while the loop refits it (None: no trust region; it caps
        one refit's lift, docs/decisions/dagger.md). Applied with ``set_params`` when the
        model has that parameter.
    """

    push: float = _f(1.2, "displacement as a fraction of the clearance deficit (integral "
                          "update)", "fraction", 0.0, 100.0, low_closed=False)
    gain: float = _f(0.6, "integral gain of the target per failure region", "dimensionless",
                     0.0, 10.0, low_closed=False)
    window: int = _f(30, "half-width of a failure window around the contacts", "samples",
                     1, 100000)
    ramp: int = _f(15, "ramp of the force-domain bump", "samples", 1, 100000)
    domain: str = _f("force", "target negatives as a force bump's response (force) or as "
                              "p0 - G / c (position)", "", choices=("force", "position"))
    direction: str = _f("fixed", "a region's away direction fixed at its first failure "
                                 "(fixed) or each failure's own (per_failure)", "",
                        choices=("fixed", "per_failure"))
    side_across: float = _f(0.5, "a contact says which side the obstacle is on when its unit "
                                 "normal's part across the path is at least this long; a "
                                 "region without such contacts is blind and sweeps both "
                                 "sides (0: every contact says it)", "fraction", 0.0, 1.0)
    deficit_floor: float = _f(0.05, "least clearance deficit of a failure, as a fraction of "
                                    "the demonstrations' spread", "fraction", 0.0, 10.0)
    margin: float = _f(0.0, "clearance the negatives aim for beyond the reported deficit "
                            "(a rollout's deficit is its deepest contact plus this)",
                       "position units", 0.0, 1.0, ros_default=0.003, ros_unit="m")
    guard: bool = _f(True, "choose the next query lambda by the shape guard's line search",
                     "bool")
    shape_bound_fraction: float = _f(0.5, "shape bound: RMSE to the lambda = 0 plan outside "
                                          "the failure windows, as a fraction of the "
                                          "demonstrations' spread", "fraction", 0.0, 100.0,
                                     low_closed=False)
    shape_window: int = _f(60, "half-width around the failure regions left out of the "
                               "shape bound; 0 means the ramp (force domain) or the window "
                               "(position domain)", "samples", 0, 100000)
    need_factor: float = _f(1.0, "a stored contact's need: its scaled depth times this",
                            "dimensionless", 0.0, 100.0, low_closed=False)
    search_range: str = _f("grid", "lambdas the guard searches: the whole grid (grid) or up "
                                   "to the trained top (trained)", "",
                           choices=("grid", "trained"))
    lambda_grid: tuple = _f(_grid(), "candidate query lambdas, increasing", "dimensionless",
                            0.0, 100.0)
    max_widenings: int = _f(4, "clearance before shape: the widest shape bound is the bound "
                               "times bound_growth to this power (0: a fixed bound)",
                            "widenings", 0, 64)
    bound_growth: float = _f(2.0, "factor of one widening of the shape bound", "factor", 1.0,
                             100.0, low_closed=False)
    widening: str = _f("clearance", "when the shape bound widens: whenever no lambda within it "
                                    "meets the stored contacts (clearance) or only instead of "
                                    "falling back to lambda = 0 (fallback, the rule of before)",
                       "", choices=("clearance", "fallback"))
    trust_region: Optional[float] = _f(None, "the model's trust region during the loop's "
                                             "refits; none when 0 (ROS) or None", "lambda = 0 "
                                             "standard deviations", 0.0, 1000.0,
                                       low_closed=False, none_as=0.0)

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _check(f, getattr(self, f.name)))

    # ------------------------------------------------------------------ derived values
    @property
    def effective_shape_window(self):
        """Samples excluded around the regions (``shape_window``, or its automatic value)."""
        if self.shape_window:
            return int(self.shape_window)
        return int(self.ramp if self.domain == "force" else self.window)

    def grid(self):
        """``lambda_grid`` as a sorted float array."""
        return np.sort(np.asarray(self.lambda_grid, dtype=float))

    def negatives_kwargs(self):
        """Keyword arguments of :class:`~pndmp_core.dagger.TargetNegatives`."""
        return dict(push=self.push, gain=self.gain, window=self.window, ramp=self.ramp,
                    domain=self.domain, direction=self.direction, side_across=self.side_across)

    def model_params(self):
        """The model parameters the loop sets before refitting (``{"trust_region": ...}``)."""
        return {"trust_region": self.trust_region}

    def replace(self, **changes):
        """A copy with ``changes`` (validated)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self):
        """A JSON-able dict of every field (the grid as a list)."""
        return {f.name: (list(v) if isinstance(v, tuple) else v)
                for f in dataclasses.fields(self) for v in [getattr(self, f.name)]}

    @classmethod
    def from_dict(cls, data):
        """The settings of :meth:`to_dict`'s dict; fields it lacks keep their defaults, keys
        that are no field are ignored (a newer sender)."""
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in dict(data).items() if k in names})


def _check(f, value):
    meta = f.metadata
    name = f.name
    if value is None:
        if f.default is not None:
            raise TypeError(f"{name} must not be None.")
        return None
    if f.type in ("bool", bool):
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{name} must be a bool, got {type(value).__name__}.")
        return bool(value)
    if meta["choices"] is not None:
        if value not in meta["choices"]:
            raise ValueError(f"{name} must be one of "
                             f"{', '.join(repr(c) for c in meta['choices'])}, got {value!r}.")
        return value
    if f.type in ("tuple", tuple):
        try:
            values = tuple(float(v) for v in np.asarray(value, dtype=float).ravel())
        except (TypeError, ValueError):
            raise TypeError(f"{name} must be a sequence of numbers, got {value!r}.") from None
        if not values or not all(np.isfinite(values)):
            raise ValueError(f"{name} must hold at least one finite number, got {value!r}.")
        if min(values) < meta["low"] or max(values) > meta["high"]:
            raise ValueError(f"{name} must lie in [{meta['low']:g}, {meta['high']:g}], got "
                             f"values from {min(values):g} to {max(values):g}.")
        return tuple(sorted(values))
    integral = f.type in ("int", int)
    kind = numbers.Integral if integral else numbers.Real
    if isinstance(value, bool) or not isinstance(value, kind):
        raise TypeError(f"{name} must be {'an integer' if integral else 'a number'}, got "
                        f"{type(value).__name__}.")
    if meta["none_as"] is not None and value == meta["none_as"]:
        return None
    low, high = meta["low"], meta["high"]
    ok = (value > low if not meta["low_closed"] else value >= low) and value <= high
    if not ok or (not integral and not np.isfinite(value)):
        bracket = "(" if not meta["low_closed"] else "["
        raise ValueError(f"{name} must be in {bracket}{low:g}, {high:g}], got {value!r}.")
    return int(value) if integral else float(value)


def settings_fields():
    """``[(name, default, ros_default, metadata)]`` of :class:`TargetLoopSettings`, in order.

    ``ros_default`` is the value a ROS parameter declares: the field's default, or its
    ``ros_default`` metadata (the collector's margin), with None written as ``none_as``
    (0.0 for ``trust_region``) and tuples as lists.
    """
    out = []
    defaults = TargetLoopSettings()
    for f in dataclasses.fields(TargetLoopSettings):
        default = getattr(defaults, f.name)
        ros = f.metadata["ros_default"] if f.metadata["ros_default"] is not None else default
        if ros is None:
            ros = f.metadata["none_as"]
        if isinstance(ros, tuple):
            ros = list(ros)
        out.append((f.name, default, ros, dict(f.metadata)))
    return out


LEGACY_KEYWORDS = {"push": "push", "integral_gain": "gain", "window": "window", "ramp": "ramp",
                   "target_domain": "domain", "direction": "direction",
                   "deficit_floor": "deficit_floor", "guard": "guard",
                   "shape_bound_fraction": "shape_bound_fraction", "shape_window": "shape_window",
                   "need_factor": "need_factor", "search_range": "search_range",
                   "lambda_grid": "lambda_grid", "shape_relax": "max_widenings"}
"""``dagger()`` keyword arguments of before :class:`TargetLoopSettings` -> its field names."""


def settings_from_legacy(settings, legacy, *, stacklevel=3):
    """``settings`` (or the defaults) with the old ``dagger()`` keywords in ``legacy`` applied.

    Each old keyword maps to one field (:data:`LEGACY_KEYWORDS`); ``shape_window=None`` and
    ``lambda_grid=None`` mean the default. A ``DeprecationWarning`` names the fields to use.
    Unknown keywords raise ``TypeError`` as a function call would.
    """
    unknown = [k for k in legacy if k not in LEGACY_KEYWORDS]
    if unknown:
        raise TypeError(f"dagger() got an unexpected keyword argument {unknown[0]!r}.")
    base = TargetLoopSettings() if settings is None else settings
    if not legacy:
        return base
    changes = {}
    for key, value in legacy.items():
        name = LEGACY_KEYWORDS[key]
        if value is None and name in ("shape_window", "lambda_grid"):
            value = 0 if name == "shape_window" else _grid()
        changes[name] = value
    warnings.warn(f"dagger(): pass settings=TargetLoopSettings("
                  f"{', '.join(f'{LEGACY_KEYWORDS[k]}=...' for k in legacy)}) instead of "
                  f"{', '.join(legacy)}.", DeprecationWarning, stacklevel=stacklevel)
    return dataclasses.replace(base, **changes)
