"""Tests of pndmp_core.model_io: versioned JSON model files."""
import json
import os
import re
import warnings

import numpy as np
import pytest

from pndmp_core import PNDMP
from pndmp_core.model_io import ModelFileError, atomic_write_text, dumps_model, loads_model


def demos(seed=0, n_demos=3, n_points=80):
    rng = np.random.default_rng(seed)
    x = np.linspace(0, 1, n_points)
    out = []
    for _ in range(n_demos):
        a = 1 + 0.1 * rng.normal(size=2)
        out.append(np.stack([a[0] * np.sin(np.pi * x), a[1] * (x + 0.3 * np.sin(3 * x))], 1))
    return out


@pytest.fixture(scope="module")
def fitted():
    pos = demos()
    neg = [pos[0] + np.array([0.0, 0.3])]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return PNDMP(n_components=3, negative_weight=0.3, random_state=0,
                     amplitude_scaling=True).fit(pos, neg, dt=0.02)


@pytest.mark.parametrize("lam", [None, 0.0, 0.13, 0.3, 0.8])
def test_round_trip_reproduces_generate_bit_for_bit(fitted, tmp_path, lam):
    path = tmp_path / "model.json"
    fitted.save(path)
    again = PNDMP.load(path)
    start, goal = np.array([0.1, -0.2]), np.array([0.05, 1.4])
    a = fitted.generate(start, goal, negative_weight=lam)
    b = again.generate(start, goal, negative_weight=lam)
    assert np.array_equal(a.position, b.position)
    assert np.array_equal(a.velocity, b.velocity)
    assert np.array_equal(a.force_covariance, b.force_covariance)
    assert again.get_params() == fitted.get_params()


def test_loaded_model_can_be_refitted(fitted, tmp_path):
    again = loads_model(PNDMP, dumps_model(fitted))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        again.partial_fit(negatives=[demos(seed=5)[0] - 0.2], dt=0.02)
    assert len(again.negative_samples_) == 2
    assert again.generate([0, 0], [0, 1], settle=False).position.shape == (200, 2)


def test_saving_is_atomic_and_leaves_no_temporary_file(fitted, tmp_path):
    path = tmp_path / "model.json"
    path.write_text("old")
    fitted.save(path)
    assert json.loads(path.read_text())["format"] == "pndmp-model"
    assert [p.name for p in tmp_path.iterdir()] == ["model.json"]


def test_other_major_version_raises(fitted):
    d = fitted.to_dict()
    d["format_version"] = [2, 0]
    msg = "model file format_version must have major version 1, got 2"
    with pytest.raises(ModelFileError, match=re.escape(msg)):
        PNDMP.from_dict(d)


def test_newer_minor_version_loads(fitted):
    d = fitted.to_dict()
    d["format_version"] = [1, 7]
    assert PNDMP.from_dict(d).generate([0, 0], [1, 1], settle=False).position.shape == (200, 2)


def test_corrupt_file_raises(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"format": "pndmp-model", "format_ver')
    with pytest.raises(ModelFileError, match=re.escape("is not valid JSON")):
        PNDMP.load(path)


def test_foreign_json_raises(tmp_path):
    path = tmp_path / "other.json"
    path.write_text('{"hello": 1}')
    with pytest.raises(ModelFileError,
                       match=re.escape("model file format must be 'pndmp-model', got None.")):
        PNDMP.load(path)


def test_missing_field_raises(fitted):
    d = fitted.to_dict()
    del d["lambda_path"]
    with pytest.raises(ModelFileError,
                       match=re.escape("model file is missing the field 'lambda_path'.")):
        PNDMP.from_dict(d)


@pytest.mark.parametrize("change, message", [
    (dict(format_version="1.0"), "model file format_version must be [major, minor], got '1.0'."),
    (dict(format_version=[1]), "model file format_version must be [major, minor], got [1]."),
    (dict(n_dims="two"), "model file has an invalid value: invalid literal for int()"),
    (dict(dmp_settings=None), "model file has an invalid value: "),
])
def test_malformed_fields_raise_a_model_file_error_that_names_them(fitted, change, message):
    d = fitted.to_dict()
    d.update(change)
    with pytest.raises(ModelFileError, match=re.escape(message)):
        PNDMP.from_dict(d)


def test_callers_catching_value_error_catch_every_model_file_error(tmp_path):
    """The CLI and the nodes catch ValueError for bad input; a bad model file is one."""
    cases = {"bad.json": "{", "foreign.json": "[1, 2]", "old.json": json.dumps(
        {"format": "pndmp-model", "format_version": [0, 9]})}
    for name, text in cases.items():
        (tmp_path / name).write_text(text)
        with pytest.raises(ValueError) as info:
            PNDMP.load(tmp_path / name)
        assert type(info.value) is ModelFileError, name
        assert str(info.value).startswith("model file"), name


def _failing_replace(src, dst):
    raise OSError(28, "No space left on device")


def test_failed_atomic_write_removes_its_temporary_file_and_keeps_the_old_file(
        tmp_path, monkeypatch):
    path = tmp_path / "model.json"
    path.write_text("old")
    monkeypatch.setattr(os, "replace", _failing_replace)
    with pytest.raises(OSError, match="No space left on device"):
        atomic_write_text(path, "new")
    assert [p.name for p in tmp_path.iterdir()] == ["model.json"]
    assert path.read_text() == "old"


def test_atomic_write_interrupted_while_writing_leaves_no_temporary_file(tmp_path,
                                                                         monkeypatch):
    """A failure inside the write itself (here: fsync), before the rename."""
    def failing_fsync(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", failing_fsync)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(tmp_path / "model.json", "new")
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_into_a_missing_folder_raises_and_creates_nothing(tmp_path):
    with pytest.raises(FileNotFoundError):
        atomic_write_text(tmp_path / "absent" / "model.json", "new")
    assert list(tmp_path.iterdir()) == []
