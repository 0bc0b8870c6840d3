"""Camera model (pndmp_core/perception/_camera.py) and the scene's overhead camera."""
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pndmp_perception import BottleDetector, CameraModel
from pndmp_sim_bridge import OverheadCamera


def _model():
    T = np.eye(4)
    T[:3, :3] = [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
    T[:3, 3] = [0.5, 0.0, 0.9]
    return CameraModel(600.0, 610.0, 320.0, 239.0, 640, 480, T)


@settings(max_examples=25, deadline=None)
@given(st.floats(0, 639), st.floats(0, 479), st.floats(0.2, 3.0))
def test_back_project_inverts_project(u, v, depth):
    cam = _model()
    p = cam.back_project([u], [v], [depth])
    uv, z = cam.project(p)
    np.testing.assert_allclose(uv[0], [u, v], atol=1e-9)
    np.testing.assert_allclose(z, [depth], rtol=1e-12)


def test_project_matches_opencv():
    import cv2
    cam = _model()
    pts = np.random.default_rng(0).uniform([0.3, -0.2, 0.0], [0.7, 0.2, 0.3], (20, 3))
    camera_from_world = np.linalg.inv(cam.world_from_camera)
    rvec, _ = cv2.Rodrigues(camera_from_world[:3, :3])
    ref, _ = cv2.projectPoints(pts, rvec, camera_from_world[:3, 3], cam.K, None)
    np.testing.assert_allclose(cam.project(pts)[0], ref[:, 0], atol=1e-9)


def test_camera_model_errors():
    with pytest.raises(ValueError, match=re.escape("fx and fy must be > 0, got (0, 1).")):
        CameraModel(0, 1, 0, 0, 4, 4, np.eye(4))
    with pytest.raises(ValueError, match=re.escape(
            "world_from_camera must have shape (4, 4), got (3, 3).")):
        CameraModel(1, 1, 0, 0, 4, 4, np.eye(3))


def test_rendered_depth_and_pixel_convention(scene):
    """Table pixels back-project to z = 0, and the cap's top face centroid projects where the
    camera model says (the renderer's pixel convention, docs/ARCHITECTURE.md)."""
    cam = OverheadCamera(scene)
    rgb, depth, model = cam.render()
    assert rgb.shape == (480, 640, 3) and rgb.dtype == np.uint8
    assert depth.shape == (480, 640) and depth.dtype == np.float32
    corners = [(5, 5), (634, 5), (5, 474), (634, 474)]
    u, v = np.array(corners).T
    table = model.back_project(u, v, depth[v, u])
    np.testing.assert_allclose(table[:, 2], 0.0, atol=1e-4)
    mask = BottleDetector().red_mask(rgb) > 0
    vv, uu = np.nonzero(mask)
    pts = model.back_project(uu, vv, depth[vv, uu])
    top = pts[:, 2] > pts[:, 2].max() - 0.002
    uv, _ = model.project(scene.cap_top_center()[None])
    np.testing.assert_allclose([uu[top].mean(), vv[top].mean()], uv[0], atol=0.25)
