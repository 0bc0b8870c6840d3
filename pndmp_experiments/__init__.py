"""The paper's experiments (docs/method.md, section 8), one module per experiment.

Each experiment is a plain function ``run_<name>(out_dir, seed=0, repeats=..., ...) -> dict``
that writes its figures (PNG, when matplotlib is installed) and its numbers
(``<name>.json``) to ``out_dir`` and returns the same numbers. ``run_all`` runs every one
into a sub-folder and writes ``report.md``. The command line is ``pndmp experiment NAME``.
"""
from importlib import import_module

__all__ = ["EXPERIMENTS", "get_experiment", "module_name"]

EXPERIMENTS = ("letters", "iterations", "extrapolation", "reversibility", "continuity",
               "obstacle2d", "baseline", "obstacles", "grasp-grid")
"""Experiment names, in the order ``all`` runs them (module: the name with ``_`` for ``-``)."""


def module_name(name):
    """The module of experiment ``name`` (``"grasp-grid"`` -> ``"grasp_grid"``)."""
    return name.replace("-", "_")


def get_experiment(name):
    """The ``run_<name>`` function of an experiment (``"all"`` is ``report.run_all``)."""
    if name == "all":
        return import_module(".report", __name__).run_all
    if name not in EXPERIMENTS:
        raise ValueError(f"experiment must be one of {', '.join(EXPERIMENTS + ('all',))}, "
                         f"got {name!r}.")
    return getattr(import_module(f".{module_name(name)}", __name__),
                   f"run_{module_name(name)}")
