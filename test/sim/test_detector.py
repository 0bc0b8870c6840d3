"""Bottle detector (pndmp_core/perception/_bottle.py): accuracy on rendered frames, the empty
box, the hidden sticker, a synthetic frame with no simulator, and the error messages."""
import math
import re

import cv2
import numpy as np
import pytest

from pndmp_perception import BottleDetector, CameraModel, draw_detection
from pndmp_sim_bridge import GraspScene, OverheadCamera

N_POSES = 27          # >= 20, three per cell


def _angle_error(a, b):
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def _random_poses(cfg, n, seed):
    rng = np.random.default_rng(seed)
    reach = cfg.cell_size / 2 - cfg.wall_thickness / 2 - cfg.bottle_radius - cfg.bottle_margin
    for i in range(n):
        xy = cfg.cell_center(i % 9) + rng.uniform(-reach, reach, 2)
        yield np.array([xy[0], xy[1], 0.0]), float(rng.uniform(-math.pi, math.pi))


def test_accuracy_over_random_poses_in_all_cells(scene):
    cam = OverheadCamera(scene)
    det = BottleDetector()
    pos_err, yaw_err, n_yaw = [], [], 0
    for pos, yaw in _random_poses(scene.config, N_POSES, seed=1):
        scene.set_bottle(pos, yaw)
        d = det.detect(*cam.render())
        assert d.found
        pos_err.append(np.linalg.norm(d.position - scene.cap_top_center()))
        if d.yaw_known:
            n_yaw += 1
            yaw_err.append(_angle_error(d.yaw, yaw))
    assert max(pos_err) <= 2e-3
    assert math.degrees(max(yaw_err)) <= 3.0
    assert n_yaw >= 0.9 * N_POSES


def test_empty_box_gives_no_detection():
    with GraspScene(seed=0, with_bottle=False) as s:
        d = BottleDetector().detect(*OverheadCamera(s).render())
    assert not d.found and d.position is None and d.yaw is None and d.confidence == 0.0


def test_hidden_sticker_reports_yaw_unknown():
    with GraspScene(seed=2, with_sticker=False) as s:
        d = BottleDetector().detect(*OverheadCamera(s).render())
        truth = s.cap_top_center()
    assert d.found and not d.yaw_known and d.yaw is None
    assert np.linalg.norm(d.position - truth) <= 2e-3


def _synthetic(yaw):
    """A flat synthetic RGB-D frame: camera 0.5 m above a plane, red disk + red square."""
    W, H, f = 320, 240, 300.0
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])         # looking down, x right, y (image down) = -y
    T[:3, 3] = [0.0, 0.0, 0.5]
    cam = CameraModel(f, f, (W - 1) / 2, (H - 1) / 2, W, H, T)
    rgb = np.full((H, W, 3), 200, np.uint8)
    depth = np.full((H, W), 0.5, np.float32)
    center = np.array([0.02, -0.01, 0.0])
    uv, _ = cam.project(np.array([center]))
    # Draw at 8x sub-pixel precision so the centroid is exact to ~0.05 px.
    shift = 3
    cu, cv_ = np.round(uv[0] * 2**shift).astype(int)
    cv2.circle(rgb, (int(cu), int(cv_)), int(round(0.015 * f / 0.5 * 2**shift)), (220, 20, 20),
               -1, cv2.LINE_8, shift)
    s_center = center + 0.025 * np.array([math.cos(yaw), math.sin(yaw), 0.0])
    half = 0.005
    corners = s_center[:2] + half * np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]])
    cuv, _ = cam.project(np.column_stack([corners, np.zeros(4)]))
    cv2.fillPoly(rgb, [np.round(cuv * 2**shift).astype(np.int32)], (220, 20, 20), cv2.LINE_8,
                 shift)
    return rgb, depth, cam, center


@pytest.mark.parametrize("yaw", [0.3, 2.0, -2.5])
def test_synthetic_frame_without_a_simulator(yaw):
    rgb, depth, cam, center = _synthetic(yaw)
    d = BottleDetector().detect(rgb, depth, cam)
    assert d.found and d.yaw_known
    # One pixel is 1.7 mm here; the disk's centroid is sub-pixel.
    assert np.linalg.norm(d.position - center) < 1e-3
    assert math.degrees(_angle_error(d.yaw, yaw)) < 3.0
    out = draw_detection(rgb, d, cam, truth=center)
    assert out.shape == rgb.shape and out.dtype == np.uint8 and not np.array_equal(out, rgb)


def test_detector_input_errors():
    det = BottleDetector()
    cam = CameraModel(1, 1, 0, 0, 4, 4, np.eye(4))
    with pytest.raises(ValueError, match=re.escape(
            "rgb must be an (H, W, 3) uint8 image, got shape (4, 4) dtype uint8.")):
        det.detect(np.zeros((4, 4), np.uint8), np.zeros((4, 4)), cam)
    with pytest.raises(ValueError, match=re.escape("depth must have shape (4, 4), got (3, 4).")):
        det.detect(np.zeros((4, 4, 3), np.uint8), np.zeros((3, 4)), cam)
    with pytest.raises(ValueError, match=re.escape(
            "sticker_distance must be (min, max) with 0 <= min < max, got (0.05, 0.01).")):
        BottleDetector(sticker_distance=(0.05, 0.01))
