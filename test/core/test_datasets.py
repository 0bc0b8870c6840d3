"""Tests of pndmp_core.datasets: letters loader, LASA loader, negative generators."""
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pndmp_core.datasets import (LASA_SHAPES, LETTERS_DT, available_letters, deform_segment,
                                 letters_dir, load_lasa, load_letters, make_letter_negatives)
from pndmp_core.datasets._letters import LETTERS_ENV


def _write_letter(folder, name, n_demos=3, n_steps=50, dt=None, seed=0):
    rng = np.random.default_rng(seed)
    pos = np.cumsum(rng.normal(size=(n_demos, 2, n_steps)), axis=2)
    arrays = dict(pos=pos)
    if dt is not None:
        arrays["dt"] = np.array(dt)
    np.savez(folder / f"{name}.npz", **arrays)
    return pos


# --------------------------------------------------------------------------- letters

def test_load_letters_matches_file_and_its_velocities(letters_folder):
    demos = load_letters("B", n_demos=10)
    raw = np.load(letters_folder / "B.npz")
    assert len(demos) == 10
    for i, (t, pos) in enumerate(demos):
        assert t.shape == (200,) and pos.shape == (200, 2)
        np.testing.assert_array_equal(pos, raw["pos"][i].T)
        # the file's velocities are np.gradient(pos) / dt: our times must have that dt
        np.testing.assert_allclose(np.gradient(pos, t, axis=0), raw["vel"][i].T, rtol=1e-12,
                                   atol=1e-9)
    np.testing.assert_allclose(np.diff(demos[0][0]), LETTERS_DT)
    assert demos[0][0][0] == 0.0


def test_available_letters_are_the_alphabet(letters_folder):
    assert available_letters() == [chr(c) for c in range(ord("A"), ord("Z") + 1)]


def test_load_letters_from_a_given_folder_with_dt(tmp_path):
    pos = _write_letter(tmp_path, "Z9", n_demos=4, n_steps=30, dt=0.05)
    demos = load_letters("Z9", data_dir=tmp_path, n_demos=2, first=1)
    assert len(demos) == 2
    np.testing.assert_array_equal(demos[0][1], pos[1].T)
    np.testing.assert_allclose(demos[1][0], 0.05 * np.arange(30))


def test_letters_dir_from_environment(tmp_path, monkeypatch):
    _write_letter(tmp_path, "Q")
    monkeypatch.setenv(LETTERS_ENV, str(tmp_path))
    assert letters_dir() == tmp_path
    assert available_letters() == ["Q"]
    assert len(load_letters("Q")) == 3


def test_letters_inputs_are_not_shared_between_calls(tmp_path):
    _write_letter(tmp_path, "A")
    first = load_letters("A", data_dir=tmp_path)
    first[0][1][:] = 0.0
    again = load_letters("A", data_dir=tmp_path)
    assert np.any(again[0][1] != 0.0)


def test_letters_errors(tmp_path, monkeypatch):
    with pytest.raises(FileNotFoundError,
                       match=re.escape(f"data_dir must be a folder of .npz letters, got "
                                       f"{tmp_path}.")):
        letters_dir(tmp_path)
    monkeypatch.setenv(LETTERS_ENV, str(tmp_path / "nowhere"))
    with pytest.raises(FileNotFoundError, match=re.escape(f"{LETTERS_ENV} must name a folder")):
        letters_dir()
    _write_letter(tmp_path, "A", n_demos=3)
    with pytest.raises(FileNotFoundError, match=re.escape("letter must be one of ['A'], got 'B'")):
        load_letters("B", data_dir=tmp_path)
    with pytest.raises(ValueError, match=re.escape("n_demos must be in [1, 3], got 4.")):
        load_letters("A", data_dir=tmp_path, n_demos=4)
    np.savez(tmp_path / "bad.npz", pos=np.zeros((3, 4)))
    with pytest.raises(ValueError, match=re.escape(
            "bad.npz 'pos' must have shape (n_demos, n_dims, n_steps), got (3, 4).")):
        load_letters("bad", data_dir=tmp_path)
    np.savez(tmp_path / "nopos.npz", x=np.zeros((3, 4)))
    with pytest.raises(ValueError, match=re.escape("must hold an array 'pos', got keys ['x']")):
        load_letters("nopos", data_dir=tmp_path)


# --------------------------------------------------------------------------- LASA

def test_load_lasa_shape_and_origin(capsys):
    demos = load_lasa("Angle")
    assert capsys.readouterr().out == ""  # the package's import-time print is swallowed
    assert len(demos) == 7 and len(LASA_SHAPES) == 30
    for t, pos in demos:
        assert t.shape == (1000,) and pos.shape == (1000, 2)
        assert t[0] == 0.0 and np.all(np.diff(t) > 0)
        np.testing.assert_allclose(pos[-1], 0.0, atol=1e-9)  # all LASA demos end at the origin


def test_load_lasa_step_keeps_the_end():
    full = load_lasa("Sine", n_demos=2)
    sub = load_lasa("Sine", n_demos=2, step=7)
    assert len(sub) == 2
    np.testing.assert_array_equal(sub[0][1][::1][:-1], full[0][1][::7])
    np.testing.assert_array_equal(sub[0][1][-1], full[0][1][-1])
    np.testing.assert_array_equal(sub[0][0][-1], full[0][0][-1])


def test_lasa_errors():
    with pytest.raises(ValueError, match=re.escape("shape must be one of ['Angle'")):
        load_lasa("Circle")
    with pytest.raises(ValueError, match=re.escape("n_demos must be in [1, 7], got 8.")):
        load_lasa("Angle", n_demos=8)


# --------------------------------------------------------------------------- negatives

def _arc(n=200):
    x = np.linspace(0, 1, n)
    return np.column_stack([10 * x, 3 * np.sin(np.pi * x)])


def test_deform_segment_closed_form():
    pos = _arc()
    t = 0.01 * np.arange(200)
    (t2, out), direction = deform_segment((t, pos), center=0.5, width=0.2, amplitude=1.5)
    x = t / t[-1]
    inside = np.abs(x - 0.5) < 0.1
    np.testing.assert_array_equal(out[~inside], pos[~inside])
    np.testing.assert_array_equal(t2, t)
    # at the apex the motion is along +x, so the left normal is +y
    np.testing.assert_allclose(direction, [0.0, 1.0], atol=1e-3)
    i = np.argmin(np.abs(x - 0.5))
    expected = 1.5 * 0.5 * (1 + np.cos(np.pi * abs(x[i] - 0.5) / 0.1))
    np.testing.assert_allclose(np.linalg.norm(out[i] - pos[i]), expected, rtol=1e-12)


def test_deform_segment_given_direction_and_no_mutation():
    pos = np.zeros((50, 3))
    keep = pos.copy()
    out, direction = deform_segment(pos, 0.5, 0.5, 2.0, direction=[0.0, 0.0, 4.0])
    np.testing.assert_array_equal(direction, [0, 0, 1])
    np.testing.assert_allclose(out[:, 2].max(), 2.0, rtol=1e-2)
    np.testing.assert_array_equal(pos, keep)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4), st.floats(0.05, 0.5), st.floats(0.05, 0.8))
def test_make_letter_negatives_properties(seed, n_neg, amplitude, width):
    rng = np.random.default_rng(seed)
    positives = [(0.01 * np.arange(200), _arc() + rng.normal(scale=0.1, size=2))
                 for _ in range(3)]
    negs, specs = make_letter_negatives(positives, n_neg, random_state=seed,
                                        amplitude=amplitude, width=width)
    again, specs2 = make_letter_negatives(positives, n_neg, random_state=seed,
                                          amplitude=amplitude, width=width)
    assert specs == specs2 and len(negs) == n_neg
    stacked = np.concatenate([p for _, p in positives])
    size = np.max(stacked.max(axis=0) - stacked.min(axis=0))  # largest bounding-box extent
    for (t, neg), (t2, neg2), spec in zip(negs, again, specs):
        np.testing.assert_array_equal(neg, neg2)
        src = positives[spec.source][1]
        disp = neg - src
        d = np.array(spec.direction)
        # start and goal kept, displacement only along the spec's unit direction
        np.testing.assert_array_equal(disp[[0, -1]], 0.0)
        np.testing.assert_allclose(np.linalg.norm(d), 1.0)
        np.testing.assert_allclose(disp - np.outer(disp @ d, d), 0.0, atol=1e-12)
        np.testing.assert_allclose(abs(spec.amplitude), amplitude * size, rtol=1e-9)
        assert np.abs(disp @ spec.direction).max() <= abs(spec.amplitude) + 1e-12
        # segment inside [0.1, 0.9] (up to round-off: 0.5 - 0.4 < 0.1 in floating point)
        assert 0.1 - 1e-12 <= spec.center - width / 2 and spec.center + width / 2 <= 0.9 + 1e-12


def test_make_letter_negatives_seeds_differ():
    positives = [_arc() + k for k in range(4)]
    a, sa = make_letter_negatives(positives, random_state=1)
    b, sb = make_letter_negatives(positives, random_state=2)
    assert sa != sb
    assert isinstance(a[0], np.ndarray) and a[0].shape == (200, 2)


def test_negative_errors():
    with pytest.raises(ValueError, match=re.escape("positives must not be empty, got 0 demos.")):
        make_letter_negatives([])
    with pytest.raises(ValueError, match=re.escape("width must be in (0, 0.8], got 0.9.")):
        make_letter_negatives([_arc()], width=0.9)
    with pytest.raises(ValueError, match=re.escape("direction must be given for 3-D demos")):
        deform_segment(np.zeros((10, 3)), 0.5, 0.2, 1.0)
    with pytest.raises(ValueError, match=re.escape("center must be in [0, 1], got 1.5.")):
        deform_segment(_arc(), 1.5, 0.2, 1.0)
