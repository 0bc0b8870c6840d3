"""Grasp scene (pndmp_sim_bridge/_scene.py): layout, bottle placement, determinism."""
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from pndmp_sim_bridge import GraspScene, SceneConfig, SimBridgeCore, cell_center

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def test_cell_layout_and_errors():
    cfg = SceneConfig()
    centers = np.array([cell_center(k, cfg.box_center, cfg.cell_size) for k in range(9)])
    # Rows along +x, columns along +y, 12 cm apart, centred on the box.
    np.testing.assert_allclose(centers.mean(axis=0), cfg.box_center, atol=1e-12)
    np.testing.assert_allclose(centers[1] - centers[0], [0.0, cfg.cell_size])
    np.testing.assert_allclose(centers[3] - centers[0], [cfg.cell_size, 0.0])
    with pytest.raises(ValueError, match=re.escape("cell must be in 0..8, got 9.")):
        cell_center(9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bottle_stands_inside_its_cell_with_margin(seed):
    with GraspScene(seed=seed) as s:
        pos, _ = s.bottle_state()
        cfg = s.config
        cell = s.cell_of(pos[:2])
        assert 0 <= cell <= 8
        c = cfg.cell_center(cell)
        room = cfg.cell_size / 2 - cfg.wall_thickness / 2 - cfg.bottle_radius
        assert np.all(np.abs(pos[:2] - c) <= room - cfg.bottle_margin + 1e-12)
        assert abs(pos[2]) < 1e-9
        # Nothing touches at rest: the closest box point is beyond the margin.
        s.client.performCollisionDetection()
        d = min(p[8] for p in s.client.getClosestPoints(s.bottle, s.box, distance=0.1))
        assert d >= cfg.bottle_margin - 1e-6


def _physics_run(seed):
    """Push the bottle over with the hand (physics): contacts and final poses."""
    with GraspScene(seed=seed, bottle_cell=4, bottle_yaw=0.3) as s:
        bridge = SimBridgeCore(s)
        pos, _ = s.bottle_state()
        a = pos + [0.0, -0.09, 0.10]
        b = pos + [0.0, 0.05, 0.10]
        bridge.move_to(a)
        bridge.hold_arm()
        out = bridge.execute(np.arange(40) * 0.02, np.linspace(a, b, 40), mode="physics",
                             fingers=0.0, stop_on_contact=False)
        for _ in range(120):
            s.client.stepSimulation()
        final = np.concatenate([*s.client.getBasePositionAndOrientation(s.bottle)])
        joints = s.arm_positions()
    return out, final, joints


def test_same_seed_gives_identical_contacts_and_final_poses():
    out1, final1, joints1 = _physics_run(0)
    out2, final2, joints2 = _physics_run(0)
    assert out1.contacts, "the hand must hit the bottle for this check to mean something"
    assert [c.index for c in out1.contacts] == [c.index for c in out2.contacts]
    np.testing.assert_array_equal(np.array([c.point for c in out1.contacts]),
                                  np.array([c.point for c in out2.contacts]))
    np.testing.assert_array_equal(out1.executed_path, out2.executed_path)
    np.testing.assert_array_equal(final1, final2)
    np.testing.assert_array_equal(joints1, joints2)
    # The bottle was actually moved by the push.
    assert np.linalg.norm(final1[:2] - _rest_xy()) > 1e-3


def _rest_xy():
    with GraspScene(seed=0, bottle_cell=4, bottle_yaw=0.3) as s:
        return s.bottle_state()[0][:2]


def test_creating_a_scene_writes_nothing_to_stdout_or_stderr(capfd):
    """PyBullet's C code prints ``argv[0]=`` on connecting; the scene silences fds 1 and 2."""
    print("before", flush=True)
    with GraspScene(seed=0):
        pass
    print("after", flush=True)
    out, err = capfd.readouterr()
    assert (out, err) == ("before\nafter\n", "")


def test_importing_pybullet_through_the_scene_prints_nothing():
    """A fresh interpreter: the build-time line that ``import pybullet`` writes is silenced."""
    code = ("from pndmp_sim_bridge import GraspScene\n"
            "GraspScene(seed=0).close()\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    assert (done.stdout, done.stderr) == ("", "")


def test_quiet_output_replays_what_was_captured_when_the_body_fails(capfd):
    from pndmp_sim_bridge._scene import _quiet_c_output

    with pytest.raises(RuntimeError, match="boom"):
        with _quiet_c_output():
            os.write(2, b"diagnostic from C\n")
            raise RuntimeError("boom")
    out, err = capfd.readouterr()
    assert (out, err) == ("", "diagnostic from C\n")
