"""Tests of ``pndmp learn`` (pndmp_core/cli/learn.py) on bags written with rosbags."""
import json

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from pndmp_cli import main
from pndmp_cli.learn import learn_from_bag
from pndmp_core.pndmp import PNDMP
from pndmp_ros import conversions as cv
from pndmp_ros._logic import TrajectoryServerCore

TOPIC = "/pndmp/demonstrations"
START = np.array([0.4, -0.2, 0.3])
GOAL = np.array([0.5, 0.2, 0.2])


def _demo(k, n=80, duration=2.0):
    t = np.linspace(0.0, duration, n)
    s = t / duration
    p = START + (GOAL - START) * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
    p[:, 2] += 0.1 * np.sin(np.pi * s) + 0.004 * k
    return t, p


def _write_bag(path, paths, plugin, extra=()):
    ts = get_typestore(Stores.ROS2_JAZZY)
    factory = cv.MessageFactory.from_typestore(ts)
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection(TOPIC, "nav_msgs/msg/Path", typestore=ts)
        for i, (t, p) in enumerate(list(paths) + list(extra)):
            msg = cv.arrays_to_path(factory, t, p, frame_id="world", stamp=10.0 + i)
            writer.write(conn, int((10 + i) * 1e9), ts.serialize_cdr(msg, "nav_msgs/msg/Path"))


@pytest.mark.parametrize("plugin", [StoragePlugin.MCAP, StoragePlugin.SQLITE3])
def test_learn_writes_a_model_the_trajectory_server_loads(tmp_path, plugin):
    demos = [_demo(k) for k in range(3)]
    negative = (demos[0][0], demos[0][1] + np.array([0.0, 0.0, 0.04]))
    bag = tmp_path / "bag"
    _write_bag(bag, demos + [negative], plugin)
    out = tmp_path / "model.json"
    assert main(["learn", "--bag", str(bag), "--topic", TOPIC, "--labels", "p,p,positive,n",
                 "--out", str(out), "--n-components", "3", "--seed", "0"]) == 0
    server = TrajectoryServerCore(negative_weight=0.5)
    ok, msg = server.load_model_file(out)
    assert ok, msg
    # the same fit done directly on the arrays (times from the stamps)
    ref = PNDMP(n_components=3, negative_weight=0.5, random_state=0).fit(demos, [negative])
    res = server.plan(START, GOAL)
    np.testing.assert_allclose(res.positions, ref.generate(START, GOAL,
                                                           negative_weight=0.5).position,
                               atol=1e-6)


def test_bad_messages_are_skipped_with_a_reason(tmp_path):
    demos = [_demo(k) for k in range(2)]
    nan = (demos[0][0], demos[0][1].copy())
    nan[1][3, 0] = np.nan
    one = (demos[0][0][:1], demos[0][1][:1])
    bag = tmp_path / "bag"
    _write_bag(bag, demos, StoragePlugin.MCAP, extra=[nan, one])
    result = learn_from_bag(str(bag), TOPIC, out=str(tmp_path / "m.json"), n_components=2)
    assert result["n_positive"] == 2
    assert [s["index"] for s in result["skipped"]] == [2, 3]
    assert "positions must be finite" in result["skipped"][0]["reason"]
    assert "must have at least 2 poses, got 1." in result["skipped"][1]["reason"]
    assert json.loads((tmp_path / "m.json").read_text())["format"] == "pndmp-model"


def test_learn_errors(tmp_path, capsys):
    bag = tmp_path / "bag"
    _write_bag(bag, [_demo(0)], StoragePlugin.MCAP)
    out = tmp_path / "m.json"
    assert main(["learn", "--bag", str(bag), "--labels", "p,n", "--out", str(out)]) == 1
    assert capsys.readouterr().err.strip() == (
        "pndmp: error: labels must give one label per message (1 on the topic): 2 labels")
    assert main(["learn", "--bag", str(bag), "--labels", "yes", "--out", str(out)]) == 1
    assert "labels must be p/positive/1 or n/negative/0: yes" in capsys.readouterr().err
    assert main(["learn", "--bag", str(bag), "--topic", "/other", "--out", str(out)]) == 1
    assert "no messages on the topic: /other" in capsys.readouterr().err
    assert main(["learn", "--bag", str(tmp_path / "nobag"), "--out", str(out)]) == 1
    assert "bag not found" in capsys.readouterr().err
    out.write_text("x")
    assert main(["learn", "--bag", str(bag), "--out", str(out)]) == 1
    assert "output exists, not overwritten" in capsys.readouterr().err
