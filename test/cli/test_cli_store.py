"""Tests of ``pndmp store list|export|import`` (pndmp_core/cli/store.py)."""
import json

import numpy as np

from pndmp_cli import main
from pndmp_ros.store import DemoStore


def _fill(data_dir):
    with DemoStore.open_dir(data_dir) as s:
        s.add(np.ones((5, 3)), np.linspace(0, 2, 5), frame_id="world", label="positive")
        r = s.add(np.zeros((4, 3)), np.arange(4.0), frame_id="world", source="rollout",
                  contacts=[{"index": 1, "point": [0, 0, 0], "normal": [0, 0, -1],
                             "depth": 0.01}])
        s.set_label(r, "negative")
        s.add(np.zeros((3, 3)), frame_id="world")


def test_list_prints_a_table_with_counts(tmp_path, capsys):
    _fill(tmp_path)
    assert main(["store", "list", "--data-dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:4] == ["id", "arrived", "(UTC)", "source"]
    assert len(out) == 5
    assert out[2].split()[3:7] == ["rollout", "negative", "world", "4"]
    assert out[-1].startswith("3 demonstrations: 1 positive, 1 negative, 1 unlabelled "
                              "(2 operator, 1 rollout)")


def test_list_json(tmp_path, capsys):
    _fill(tmp_path)
    assert main(["store", "list", "--data-dir", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["label"] for r in data["demonstrations"]] == ["positive", "negative", None]
    assert data["demonstrations"][0]["duration"] == 2.0
    assert data["demonstrations"][2]["duration"] is None


def test_export_then_import_into_another_store(tmp_path, capsys):
    _fill(tmp_path / "a")
    out = tmp_path / "x.jsonl"
    assert main(["store", "export", "--data-dir", str(tmp_path / "a"), "--out", str(out)]) == 0
    assert len(out.read_text().splitlines()) == 3
    assert main(["store", "import", "--data-dir", str(tmp_path / "b"), str(out)]) == 0
    assert "imported 3 demonstrations" in capsys.readouterr().out
    with DemoStore.open_dir(tmp_path / "a") as a, DemoStore.open_dir(tmp_path / "b") as b:
        for x, y in zip(a.list(), b.list()):
            np.testing.assert_array_equal(x.points, y.points)
            assert (x.label, x.source, x.contacts) == (y.label, y.source, y.contacts)


def test_export_never_overwrites(tmp_path, capsys):
    _fill(tmp_path)
    out = tmp_path / "x.jsonl"
    out.write_text("keep")
    assert main(["store", "export", "--data-dir", str(tmp_path), "--out", str(out)]) == 1
    assert capsys.readouterr().err.strip() == (f"pndmp: error: output exists, not "
                                               f"overwritten: {out}")
    assert out.read_text() == "keep"


def test_missing_store_and_bad_import_are_one_line_errors(tmp_path, capsys):
    assert main(["store", "list", "--data-dir", str(tmp_path / "none")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("pndmp: error: no demonstration store: ")
    assert not (tmp_path / "none").exists()
    bad = tmp_path / "bad.jsonl"
    bad.write_text("{\"points\": 1}\n")
    assert main(["store", "import", "--data-dir", str(tmp_path), str(bad)]) == 1
    assert "pndmp: error: import line 1 must be a demonstration" in capsys.readouterr().err


def test_store_without_action_prints_help(capsys):
    assert main(["store"]) == 2
    assert "list" in capsys.readouterr().out
