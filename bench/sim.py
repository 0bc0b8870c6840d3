"""Simulation-bridge benchmarks: camera, detector (speed and accuracy), playback, DAgger demo.

Run:  .venv/bin/python bench/sim.py  [--poses N] [--quick]

Rows:

- camera frame render time at 640x480 (TinyRenderer, DIRECT mode), per frame;
- bottle detector time per 640x480 frame, and its accuracy over ``--poses`` (default 63, at
  least 50) random bottle poses cycling through all nine cells: position error (cap top centre,
  3-D), yaw error where a yaw is reported, the fraction of poses with a yaw, and detections on
  frames of the empty box;
- kinematic playback time per waypoint (IK + contacts + clearance, 200-waypoint transfer);
- the whole DAgger grasp demo (detection, fits, both phases, lambda = 0 baseline, physics).

Timings are medians unless marked; the accuracy targets of issue 4 are printed beside the
measured values.
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pndmp_perception import BottleDetector  # noqa: E402
from pndmp_sim_bridge import GraspScene, OverheadCamera, play_path  # noqa: E402
from pndmp_sim_bridge.experts import transfer_demonstrations  # noqa: E402


def _angle_error(a, b):
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def detector_rows(n_poses, seed=11):
    rows = []
    scene = GraspScene(seed=0)
    cam = OverheadCamera(scene)
    det = BottleDetector()
    cfg = scene.config
    rng = np.random.default_rng(seed)
    reach = cfg.cell_size / 2 - cfg.wall_thickness / 2 - cfg.bottle_radius - cfg.bottle_margin
    render_t, det_t, pos_err, yaw_err, n_yaw, n_found = [], [], [], [], 0, 0
    first_detect = det.detect(*cam.render()).time  # warm-up (OpenCV's first call)
    for i in range(n_poses):
        xy = cfg.cell_center(i % 9) + rng.uniform(-reach, reach, 2)
        yaw = float(rng.uniform(-math.pi, math.pi))
        scene.set_bottle([xy[0], xy[1], 0.0], yaw)
        t0 = time.perf_counter()
        rgb, depth, model = cam.render()
        render_t.append(time.perf_counter() - t0)
        d = det.detect(rgb, depth, model)
        det_t.append(d.time)
        if d.found:
            n_found += 1
            pos_err.append(float(np.linalg.norm(d.position - scene.cap_top_center())))
            if d.yaw_known:
                n_yaw += 1
                yaw_err.append(math.degrees(_angle_error(d.yaw, yaw)))
    scene.close()
    empty = GraspScene(seed=0, with_bottle=False)
    ecam = OverheadCamera(empty)
    empty_found = sum(det.detect(*ecam.render()).found for _ in range(10))
    empty.close()
    pe = np.array(pos_err) * 1e3
    ye = np.array(yaw_err)
    rows.append(("camera render 640x480 (ms/frame)", 1e3 * statistics.median(render_t),
                 f"mean {1e3 * np.mean(render_t):.1f}"))
    rows.append(("detector 640x480 (ms/frame)", 1e3 * statistics.median(det_t),
                 f"max {1e3 * max(det_t):.2f} after a warm-up call of "
                 f"{1e3 * first_detect:.2f}; target < 5"))
    rows.append((f"detector found ({n_poses} poses)", n_found / n_poses, "fraction"))
    rows.append(("position error mean (mm)", pe.mean(), f"max {pe.max():.2f}; target <= 2"))
    rows.append(("yaw error mean (deg)", ye.mean() if ye.size else float("nan"),
                 f"max {ye.max():.2f}; target <= 3" if ye.size else "no yaw"))
    rows.append(("yaw reported (fraction of poses)", n_yaw / n_poses, "target >= 0.9"))
    rows.append(("detections on the empty box (of 10)", float(empty_found), "target 0"))
    return rows


def playback_rows(repeats=5):
    scene = GraspScene(seed=0, with_bottle=False)
    demos, _ = transfer_demonstrations(1, random_state=0)
    path = demos[0][1]
    q = scene.client.getQuaternionFromEuler((math.pi, 0, 0))
    orn = np.tile(q, (len(path), 1))
    times = []
    for _ in range(repeats + 1):
        scene.reset_robot()
        res = play_path(scene, path, orn)
        times.append(res.wall_time / len(path))
    scene.close()
    return [("kinematic playback (ms/waypoint)", 1e3 * statistics.median(times[1:]),
             f"{len(path)} waypoints, IK + contacts + clearance")]


def demo_rows(repeats=1):
    from pndmp_sim_bridge.demos import grasp_demo
    walls, iters = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = grasp_demo(None, seed=0)
        walls.append(time.perf_counter() - t0)
        iters.append(r["transfer"]["n_iter"])
    return [("DAgger grasp demo wall time (s)", statistics.median(walls),
             f"success={r['success']}, transfer iterations {iters[-1]}, "
             f"physics {r['timings'].get('physics', float('nan')):.2f} s")]


def build_parser():
    """The command line of this script (importable, so that the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=63, help="detector poses (>= 50)")
    parser.add_argument("--quick", action="store_true", help="18 poses, no demo row")
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    warnings.simplefilter("ignore")
    n = 18 if args.quick else max(args.poses, 50)
    rows = detector_rows(n) + playback_rows()
    if not args.quick:
        rows += demo_rows()
    width = max(len(r[0]) for r in rows)
    print(f"{'row':<{width}}  {'value':>10}  note")
    for name, value, note in rows:
        print(f"{name:<{width}}  {value:>10.3f}  {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
