"""The 2D letters handwriting set (PbDlib, see ../shared/data/2Dletters/SOURCE.md).

One ``<L>.npz`` per letter with ``pos``, ``vel``, ``acc`` of shape (n_demos, 2, 200), sampled
at dt = 0.01 s (``vel`` is ``np.gradient(pos) / dt``). Origin: PbDlib (S. Calinon, Idiap;
PbDlib-matlab is GPL-3.0, pbdlib-python says MIT); third-party data, not relicensed here and
not shipped with pndmp.

The folder is resolved in this order (:func:`letters_dir`):

1. the ``data_dir`` argument, else the environment variable ``PNDMP_LETTERS_DIR`` (either
   one is used as is: an error if it holds no ``.npz`` file);
2. ``shared/data/2Dletters`` beside the repository (the repository's sibling, found from this
   file's location and from the working directory);
3. the cache ``<data_home>/2Dletters`` (default ``~/.cache/pndmp/2Dletters``, see
   :func:`~pndmp_core.datasets.get_data_home`) when it holds all 26 letters;
4. otherwise, with ``download_if_missing=True`` (the default), the letters are downloaded
   into that cache from PbDlib at a pinned commit and checked against their sha256
   (:func:`~pndmp_core.datasets.fetch_letters`), once.
"""
from __future__ import annotations

import logging
import numbers
import os
from pathlib import Path

import numpy as np

from ..validation import check_scalar
from ._download import fetch_letters, letters_cache_dir, missing_letters

__all__ = ["LETTERS", "LETTERS_DT", "LETTERS_ENV", "available_letters", "letters_dir",
           "load_letters"]

logger = logging.getLogger(__name__)

LETTERS_DT = 0.01
"""Sampling step of the 2D letters, in seconds."""

LETTERS_ENV = "PNDMP_LETTERS_DIR"
"""Environment variable that points to a letters folder."""

_RELATIVE = Path("shared") / "data" / "2Dletters"

LETTERS = tuple(chr(c) for c in range(ord("A"), ord("Z") + 1))
"""The 26 letter names, ``"A"`` to ``"Z"``."""


def _candidates():
    here = Path(__file__).resolve()
    repo = here.parents[2]              # <repo>/pndmp_core/datasets/_letters.py
    yield repo.parent / _RELATIVE       # <repo>/../shared/data/2Dletters
    cwd = Path.cwd()
    yield cwd.parent / _RELATIVE
    yield cwd / _RELATIVE


def _has_letters(path):
    return path.is_dir() and any(path.glob("*.npz"))


def letters_dir(data_dir=None, *, data_home=None, download_if_missing=True):
    """Resolve the 2D letters folder, downloading the letters into the cache if needed.

    The order is the module's (``data_dir``, ``$PNDMP_LETTERS_DIR``, ``../shared`` beside the
    repository, the cache, a download into the cache).

    Parameters
    ----------
    data_dir : str or path-like, optional
        A folder of ``<name>.npz`` files in the 2D letters format. When given it is used as is.
    data_home : str or path-like, optional
        Parent folder of the cache ``<data_home>/2Dletters``; default ``$PNDMP_DATA_HOME``,
        else ``~/.cache/pndmp`` (see :func:`~pndmp_core.datasets.get_data_home`).
    download_if_missing : bool, default=True
        When no folder is found, download the 26 letters (3.2 MB) into the cache; when False,
        raise ``FileNotFoundError`` instead.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    FileNotFoundError
        When ``data_dir`` (or ``$PNDMP_LETTERS_DIR``) holds no ``.npz`` file, or when no
        location holds the letters and ``download_if_missing`` is False. The message lists
        the places tried and how to get the data.
    LettersDownloadError
        (an ``OSError``) When the download fails (offline, wrong sha256); see
        :func:`~pndmp_core.datasets.fetch_letters`.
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
        if str(path) not in tried:
            tried.append(str(path))
    cache = letters_cache_dir(data_home)
    missing = missing_letters(cache)
    if not missing:
        return cache
    if download_if_missing:
        return fetch_letters(data_home=data_home)
    state = "absent" if len(missing) == len(LETTERS) else f"lacks {', '.join(missing)}"
    raise FileNotFoundError(
        "2D letters folder not found; tried " + ", ".join(tried)
        + f" and the cache {cache} ({state}). Download them (3.2 MB, once) with "
        f"`pndmp data letters` or pndmp_core.datasets.fetch_letters(), or pass data_dir or "
        f"set {LETTERS_ENV} to a folder of the letters' .npz files.")


def available_letters(data_dir=None, *, data_home=None, download_if_missing=True):
    """Names (file stems) of the letters in the folder, sorted.

    The parameters are those of :func:`letters_dir`.
    """
    folder = letters_dir(data_dir, data_home=data_home, download_if_missing=download_if_missing)
    return sorted(p.stem for p in folder.glob("*.npz"))


def load_letters(letter, *, data_dir=None, n_demos=None, first=0, data_home=None,
                 download_if_missing=True):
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
    data_home : str or path-like, optional
        Parent folder of the letters cache; see :func:`letters_dir`.
    download_if_missing : bool, default=True
        Download the letters into the cache when no folder holds them; see
        :func:`letters_dir`.

    Returns
    -------
    demos : list of (times, positions)
        ``times`` of shape (M,) in seconds from 0 with step ``dt`` (the file's ``dt`` entry if
        it has one, else 0.01 s); ``positions`` of shape (M, n_dims).

    Raises
    ------
    FileNotFoundError
        When the letter's file is missing, or no folder is found and ``download_if_missing``
        is False.
    LettersDownloadError
        (an ``OSError``) When the letters had to be downloaded and could not be.
    ValueError
        When the file is not in the letters format or ``n_demos`` is out of range.
    """
    folder = letters_dir(data_dir, data_home=data_home, download_if_missing=download_if_missing)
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
