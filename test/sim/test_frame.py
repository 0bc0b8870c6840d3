"""Transfer frame (pndmp_sim_bridge/_frame.py)."""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pndmp_sim_bridge import TaskFrame

coords = st.floats(-1.0, 1.0)


@settings(max_examples=30, deadline=None)
@given(st.tuples(coords, coords, coords), st.tuples(coords, coords, coords))
def test_round_trip_and_axes(a, b):
    a, b = np.array(a), np.array(b)
    f = TaskFrame(a, b)
    pts = np.array([a, b, a + b])
    np.testing.assert_allclose(f.to_world(f.to_task(pts)), pts, atol=1e-12)
    ta, tb = f.to_task(a), f.to_task(b)
    np.testing.assert_allclose(ta[:2], 0.0, atol=1e-12)
    assert abs(tb[1]) < 1e-9 and tb[0] >= -1e-12          # the goal lies on +x
    np.testing.assert_allclose(tb[2], b[2])                # heights stay absolute
    np.testing.assert_allclose(tb[0], np.linalg.norm((b - a)[:2]), atol=1e-9)
    v = np.array([0.3, -0.2, 0.5])
    np.testing.assert_allclose(np.linalg.norm(f.vector_to_task(v)), np.linalg.norm(v))
    np.testing.assert_allclose(f.vector_to_world(f.vector_to_task(v)), v, atol=1e-12)
