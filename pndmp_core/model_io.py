"""Versioned JSON model files for :class:`pndmp_core.PNDMP`.

Layout (``format`` = ``"pndmp-model"``, ``format_version`` = ``[major, minor]``)::

    {
      "format": "pndmp-model", "format_version": [1, 1], "library_version": "0.1.0",
      "hyperparameters": {...PNDMP.get_params()...},
      "dmp_settings": {...DMPSettings.to_dict()...},
      "n_dims": D, "duration": T,
      "lambda_path": {...LambdaPath.to_dict()...},     # standardised frame + the scaling
      "training_data": {"positive_samples": [...], "negative_samples": [...],
                        "positive_paths": [...]},
      "orientation": {...OrientationGMR.to_dict()...}  # only when orientation was learned
    }

Version 1.1 added the optional ``orientation``; 1.0 files (without it) load as models without
orientation.

Floats are written with Python's shortest round-trip repr, so a model loaded from a file
generates bit-for-bit the same trajectories as the one that was saved. A file of another
major version, or one that is not valid JSON or lacks a field, raises
:class:`ModelFileError` (a ValueError) that says which. Files are written atomically: to a
temporary file in the same folder, flushed and fsynced, then renamed over the target.
"""
from __future__ import annotations

import json
import math
import os
import tempfile

import numpy as np

from ._version import __version__
from .dmp import DMPSettings, OrientationGMR
from .extrapolation import LambdaPath

__all__ = ["FORMAT", "FORMAT_VERSION", "ModelFileError", "model_to_dict", "model_from_dict",
           "save_model", "load_model", "dumps_model", "loads_model",
           "atomic_write_text", "to_jsonable"]

FORMAT = "pndmp-model"
FORMAT_VERSION = (1, 1)


class ModelFileError(ValueError):
    """A model file that cannot be read: corrupt, incomplete or of another major version."""


def model_to_dict(model):
    """Serialise a fitted PNDMP to a JSON-able dict."""
    from .validation import check_is_fitted

    check_is_fitted(model, "path_")
    d = {
        "format": FORMAT,
        "format_version": list(FORMAT_VERSION),
        "library_version": __version__,
        "hyperparameters": model.get_params(),
        "dmp_settings": model.settings_.to_dict(),
        "scaled_dims": [bool(v) for v in model.scaled_dims_],
        "n_dims": int(model.n_dims_),
        "duration": float(model.duration_),
        "lambda_path": model.path_.to_dict(),
        "training_data": {
            "positive_samples": [a.tolist() for a in model.positive_samples_],
            "negative_samples": [a.tolist() for a in model.negative_samples_],
            "positive_paths": [a.tolist() for a in model.positive_paths_],
        },
    }
    orientation = getattr(model, "orientation_", None)
    if orientation is not None:
        d["orientation"] = orientation.to_dict()
    return d


def model_from_dict(cls, d):
    """Rebuild a fitted model of class ``cls`` from :func:`model_to_dict` output."""
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        got = d.get("format") if isinstance(d, dict) else type(d).__name__
        raise ModelFileError(f"model file format must be {FORMAT!r}, got {got!r}.")
    version = d.get("format_version")
    if (not isinstance(version, list) or len(version) != 2
            or not all(isinstance(v, int) for v in version)):
        raise ModelFileError(f"model file format_version must be [major, minor], got {version!r}.")
    if version[0] != FORMAT_VERSION[0]:
        raise ModelFileError(
            f"model file format_version must have major version {FORMAT_VERSION[0]}, got "
            f"{version[0]} (written by pndmp {d.get('library_version', '?')}); re-train or "
            "convert the model with a matching pndmp version."
        )
    try:
        data = d["training_data"]
        model = cls.from_state(
            d["hyperparameters"],
            settings=DMPSettings.from_dict(d["dmp_settings"]),
            scaled_dims=d["scaled_dims"],
            n_dims=int(d["n_dims"]),
            duration=float(d["duration"]),
            path=LambdaPath.from_dict(d["lambda_path"]),
            positive_samples=[np.asarray(a, dtype=float) for a in data["positive_samples"]],
            negative_samples=[np.asarray(a, dtype=float) for a in data["negative_samples"]],
            positive_paths=[np.asarray(a, dtype=float) for a in data["positive_paths"]],
            orientation=(OrientationGMR.from_dict(d["orientation"])
                         if d.get("orientation") is not None else None),
        )
    except KeyError as exc:
        raise ModelFileError(f"model file is missing the field {exc.args[0]!r}.") from None
    except (TypeError, ValueError) as exc:
        raise ModelFileError(f"model file has an invalid value: {exc}") from None
    return model


def atomic_write_text(path, text):
    """Write ``text`` to ``path`` atomically (temporary file, fsync, rename, fsync folder)."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".json", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    dir_fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def to_jsonable(obj):
    """Convert numpy scalars and arrays, tuples and paths to JSON types, recursively.

    Dict keys become strings; non-finite floats become ``None`` (JSON has no NaN). Floats keep
    their exact value (Python's shortest round-trip repr when dumped).

    Parameters
    ----------
    obj : any
        Nested dicts, lists, tuples, numpy arrays and scalars, paths, plain values.

    Returns
    -------
    object
        The same structure made of dict, list, str, int, float, bool and None.
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return obj


def dumps_model(model):
    """The model file's text (JSON) for ``model``."""
    return json.dumps(to_jsonable(model_to_dict(model)))


def loads_model(cls, text):
    """Rebuild a model from a model file's text; raise :class:`ModelFileError` if corrupt."""
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ModelFileError(f"model text is not valid JSON: {exc}") from None
    return model_from_dict(cls, d)


def save_model(model, path):
    """Write ``model`` to ``path`` as versioned JSON, atomically."""
    atomic_write_text(path, dumps_model(model))


def load_model(cls, path):
    """Read a model file; raise :class:`ModelFileError` on a corrupt or foreign file."""
    try:
        with open(path, encoding="utf-8") as fh:
            d = json.load(fh)
    except json.JSONDecodeError as exc:
        raise ModelFileError(f"model file {os.fspath(path)!r} is not valid JSON: {exc}") from None
    return model_from_dict(cls, d)
