"""Tests of ``pndmp experiment``: refusal to overwrite, a tiny run through the CLI."""
import json

from pndmp_cli import main


def test_cli_refuses_a_non_empty_output_folder(tmp_path, capsys):
    (tmp_path / "keep.txt").write_text("mine")
    assert main(["experiment", "continuity", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.strip() == (f"pndmp: error: output folder exists and is not empty (use --force "
                           f"to write into it): {tmp_path}")
    assert (tmp_path / "keep.txt").read_text() == "mine"


def test_cli_runs_an_experiment_and_prints_its_table(tmp_path, capsys):
    out = tmp_path / "rev"
    assert main(["experiment", "reversibility", "--out", str(out), "--no-plot",
                 "--seed", "2"]) == 0
    stdout = capsys.readouterr().out
    assert stdout.startswith("== reversibility")
    assert "classic DMP (scaling on)" in stdout and "GMR-DMP (scaling off)" in stdout
    data = json.loads((out / "reversibility.json").read_text())
    assert data["seed"] == 2 and data["figures"] == []
    # a second run needs --force, and then overwrites
    assert main(["experiment", "reversibility", "--out", str(out), "--no-plot"]) == 1
    assert main(["experiment", "reversibility", "--out", str(out), "--no-plot",
                 "--force"]) == 0
    assert json.loads((out / "reversibility.json").read_text())["seed"] == 0


def test_cli_rejects_bad_values(tmp_path, capsys):
    assert main(["experiment", "letters", "--out", str(tmp_path / "x"), "--repeats", "0"]) == 1
    assert "pndmp: error: --repeats must be >= 1: 0" in capsys.readouterr().err
