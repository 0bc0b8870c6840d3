"""The 2D letters handwriting set (PbDlib, see ../shared/data/2Dletters/SOURCE.md).

One ``<L>.npz`` per letter with ``pos``, ``vel``, ``acc`` of shape (n_demos, 2, 200), sampled
at dt = 0.01 s (``vel`` is ``np.gradient(pos) / dt``). Origin: PbDlib (S. Calinon, Idiap;
PbDlib-matlab is GPL-3.0, pbdlib-python says MIT); third-party data, not relicensed here.

The folder is resolved in this order: the ``data_dir`` argument, the environment variable
``PNDMP_LETTERS_DIR``, then ``shared/data/2Dletters`` beside the repository (the repository's
sibling, found from this file's location and from the working directory).
"""
from __future__ import annotations

import logging
import numbers
import os
from pathlib import Path

import numpy as np

from ..validation import check_scalar

__all__ = ["LETTERS_DT", "LETTERS_ENV", "available_letters", "letters_dir", "load_letters"]

logger = logging.getLogger(__name__)

LETTERS_DT = 0.01
"""Sampling step of the 2D letters, in seconds."""

LETTERS_ENV = "PNDMP_LETTERS_DIR"
"""Environment variable that points to a letters folder."""

_RELATIVE = Path("shared") / "data" / "2Dletters"


def _candidates():
    here = Path(__file__).resolve()
    repo = here.parents[2]              # <repo>/pndmp_core/datasets/_letters.py
    yield repo.parent / _RELATIVE       # <repo>/../shared/data/2Dletters
    cwd = Path.cwd()
    yield cwd.parent / _RELATIVE
    yield cwd / _RELATIVE


def _has_letters(path):
    return path.is_dir() and any(path.glob("*.npz"))


def letters_dir(data_dir=None):
    """Resolve the 2D letters folder.

    Parameters
    ----------
    data_dir : str or path-like, optional
        A folder of ``<name>.npz`` files in the 2D letters format. When given it is used as is.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    FileNotFoundError
        When ``data_dir`` (or ``$PNDMP_LETTERS_DIR``) holds no ``.npz`` file, or when no
        default location does.
    """
    if data_dir is not None:
        path = Path(data_dir).expanduser()
        if not _has_letters(path):
            raise FileNotFoundError(f"data_dir must be a folder of .npz letters, got {path}.")
        return path
    env = os.environ.get(LETTERS_ENV)
    if env:
        path = Path(env).expanduser()
        if not _has_letters(path):
            raise FileNotFoundError(
                f"{LETTERS_ENV} must name a folder of .npz letters, got {path}.")
        return path
    tried = []
    for path in _candidates():
        if _has_letters(path):
            return path.resolve()
        tried.append(str(path))
    raise FileNotFoundError(
        "2D letters folder not found; tried " + ", ".join(tried)
        + f"; pass data_dir or set {LETTERS_ENV}.")


def available_letters(data_dir=None):
    """Names (file stems) of the letters in the folder, sorted."""
    return sorted(p.stem for p in letters_dir(data_dir).glob("*.npz"))


def load_letters(letter, *, data_dir=None, n_demos=None, first=0):
    """Load the demonstrations of one letter.

    Parameters
    ----------
    letter : str
        File stem, e.g. ``"B"``.
    data_dir : str or path-like, optional
        Folder of the letters; see :func:`letters_dir`.
    n_demos : int, optional
        Number of demonstrations to return (default: all from ``first`` on).
    first : int, default=0
        Index of the first demonstration returned.

    Returns
    -------
    demos : list of (times, positions)
        ``times`` of shape (M,) in seconds from 0 with step ``dt`` (the file's ``dt`` entry if
        it has one, else 0.01 s); ``positions`` of shape (M, n_dims).

    Raises
    ------
    FileNotFoundError
        When the letter's file is missing.
    ValueError
        When the file is not in the letters format or ``n_demos`` is out of range.
    """
    folder = letters_dir(data_dir)
    path = folder / f"{letter}.npz"
    if not path.is_file():
        raise FileNotFoundError(
            f"letter must be one of {available_letters(folder)}, got {letter!r} ({path}).")
    with np.load(path) as data:
        if "pos" not in data:
            raise ValueError(f"{path} must hold an array 'pos', got keys {sorted(data.files)}.")
        pos = np.asarray(data["pos"], dtype=float)
        dt = float(data["dt"]) if "dt" in data else LETTERS_DT
    if pos.ndim != 3 or pos.shape[2] < 2:
        raise ValueError(
            f"{path.name} 'pos' must have shape (n_demos, n_dims, n_steps), got {pos.shape}.")
    total = pos.shape[0]
    check_scalar(first, "first", kind=numbers.Integral, low=0, high=total - 1)
    if n_demos is None:
        n_demos = total - first
    check_scalar(n_demos, "n_demos", kind=numbers.Integral, low=1, high=total - first)
    times = np.arange(pos.shape[2]) * dt
    logger.debug("loaded %d demos of %s from %s", n_demos, letter, path)
    return [(times.copy(), pos[i].T.copy()) for i in range(first, first + n_demos)]
