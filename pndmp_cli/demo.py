"""Run an end-to-end demonstration: letters, grasp (simulated Panda), obstacle, or ros.

  pndmp demo letters   learn a 2D letter with negatives (pndmp_experiments.letters_demo)
  pndmp demo grasp     camera -> bottle detection -> PNDMP approach and transfer -> DAgger on
                       the walls of the grid box -> physics replay (pndmp_sim_bridge.demos)
  pndmp demo obstacle  DAgger around an unmodelled box obstacle on the Panda's reach
  pndmp demo ros       the four ROS 2 nodes as processes over DDS (loopback only), driven
                       over topics and services as a user would, until the rollout clears
                       an unmodelled pillar (pndmp_ros.ros_demo; needs rclpy)

Each writes its PNG figures and JSON results to --out and prints a summary table; the grasp and
obstacle demos print one progress line per DAgger iteration on stderr.
"""
from __future__ import annotations

import contextlib
import importlib
import importlib.util
import logging
import math
import os
import sys

from pndmp_cli import CLIError

DEMOS = ("letters", "grasp", "obstacle", "ros")
_OUTPUTS = {"letters": ("letters_demo.json", "letters_demo.png"),
            "ros": ("ros_demo.json", "trajectories.png"),
            "grasp": ("grasp.json", "grasp_detection.png", "grasp_trajectories.png"),
            "obstacle": ("obstacle.json", "obstacle_trajectories.png")}


def add_arguments(parser):
    parser.add_argument("name", choices=DEMOS, help="which demo")
    parser.add_argument("--out", default=os.path.join("out", "demo"),
                        help="output folder (default: out/demo)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    parser.add_argument("--max-iter", type=int, default=6,
                        help="maximum DAgger iterations per phase (grasp, obstacle; default 6)")
    parser.add_argument("--gui", action="store_true", help="show the PyBullet GUI")
    parser.add_argument("--force", action="store_true",
                        help="overwrite the demo's existing output files")


def _import(module, name):
    try:
        return getattr(importlib.import_module(module), name)
    except ModuleNotFoundError as exc:
        raise CLIError("missing dependency for this demo", exc.name) from None


def _phase_rows(name, phase):
    """Summary rows ``(label, value)`` of one DAgger phase (none when it did not run)."""
    if not phase:
        return []
    clear = phase["iterations"][-1]["min_clearance"]
    if phase.get("repeats"):
        status = f"{phase['status']}, executed once (the plan repeats at every iteration)"
    else:
        status = f"{phase['status']} after {phase['n_iter']} iteration(s)"
    return [(f"{name}: status", status),
            (f"{name}: final min clearance (mm)",
             "n/a" if clear is None else f"{1e3 * clear:.2f}")]


def _summary_rows(name, result):
    """The summary table of a demo's ``result`` as ``(label, value)`` rows."""
    rows = []
    if name == "grasp":
        det = result["detection"]
        rows.append(("bottle found", det["found"]))
        if det["found"]:
            rows.append(("detection error (mm)", f"{1e3 * det['position_error']:.2f}"))
            rows.append(("yaw (deg)", "unknown" if det["yaw"] is None else
                         f"{math.degrees(det['yaw']):.1f}"))
            rows.append(("detector time (ms)", f"{1e3 * det['time']:.2f}"))
        task = result["task"]
        rows.append(("transfer", f"cell {task['bottle_cell']} -> cell {task['target_cell']}"))
        sel = task.get("selection")
        if sel:
            verdict = "collides" if sel["collides"] else "clears (no pair collides)"
            rows.append(("task seed", f"{result['task_seed']} (requested {result['seed']})"))
            rows.append(("pair chosen because",
                         f"its lambda=0 plan {verdict}: min clearance "
                         f"{1e3 * sel['min_clearance']:.2f} mm, margin "
                         f"{1e3 * result['safety_margin']:.0f} mm ({len(sel['checked'])} "
                         "candidate(s) checked)"))
            rows.append(("pair rule", sel["rule"]))
        rows += _phase_rows("approach", result.get("approach"))
        rows += _phase_rows("transfer (PNDMP)", result.get("transfer"))
        rows += _phase_rows("transfer (lambda=0)", result.get("baseline_lambda0"))
        phys = result.get("physics")
        if phys:
            rows.append(("physics replay", "bottle placed" if phys["success"] else "failed"))
            rows.append(("bottle final cell", phys["final_cell"]))
            rows.append(("placement error (mm)", f"{1e3 * phys['placement_error']:.2f}"))
    elif name == "obstacle":
        rows += _phase_rows("reach (PNDMP)", result)
        rows += _phase_rows("reach (lambda=0)", result.get("baseline_lambda0"))
    else:
        rows += [(key, value) for key, value in result.items()
                 if isinstance(value, (int, float, str, bool))]
    if "timings" in result:
        rows.append(("wall time (s)", f"{result['timings']['total']:.2f}"))
    return rows


def _summary(name, result, out, stream=None):
    """Print the demo's summary: its rows (labels padded to the longest), then the letters
    demo's per-lambda table, then where the results are."""
    stream = sys.stdout if stream is None else stream
    rows = _summary_rows(name, result)
    width = max((len(label) for label, _ in rows), default=0)
    print(f"== pndmp demo {name}", file=stream)
    for label, value in rows:
        print(f"{label:<{width}}  {value}", file=stream)
    if name == "letters":
        print(f"{'negative weight':>16} {'dist. to negatives':>19} "
              f"{'RMSE to nearest positive':>25} {'goal error':>11}", file=stream)
        for r in result["rows"]:
            print(f"{r['negative_weight']:>16.2f} {r['distance_to_negatives']:>19.3f} "
                  f"{r['rmse_to_nearest_positive']:>25.3f} {r['goal_error']:>11.4f}",
                  file=stream)
    print(f"results: {out}", file=stream)


@contextlib.contextmanager
def _one_line_per_iteration(verbose):
    """The demos print a progress line per DAgger iteration: the DAgger loop's own INFO line
    for it is dropped meanwhile (kept with --verbose), warnings still show."""
    logger = logging.getLogger("pndmp_core.dagger")
    level = logger.level
    if not verbose:
        logger.setLevel(logging.WARNING)
    try:
        yield
    finally:
        logger.setLevel(level)


def main(args) -> int:
    out = args.out
    existing = [f for f in _OUTPUTS[args.name] if os.path.exists(os.path.join(out, f))]
    if existing and not args.force:
        raise CLIError("output exists (use --force to overwrite)",
                       os.path.join(out, existing[0]))
    if args.max_iter < 1:
        raise CLIError("--max-iter must be >= 1", args.max_iter)
    os.makedirs(out, exist_ok=True)
    if args.name == "ros":
        return _ros(args, out)
    if args.name == "letters":
        result = _import("pndmp_experiments.letters_demo", "letters_demo")(out, seed=args.seed)
    else:
        fn = _import("pndmp_sim_bridge.demos", f"{args.name}_demo")
        with _one_line_per_iteration(getattr(args, "verbose", False)):
            result = fn(out, seed=args.seed, max_iter=args.max_iter, gui=args.gui,
                        progress_stream=sys.stderr)
    _summary(args.name, result, out)
    return 0 if result.get("success", True) else 1


def _ros(args, out):
    """``pndmp demo ros``: the transcript is the demo's output; exit 1 unless it cleared."""
    if importlib.util.find_spec("rclpy") is None:
        raise CLIError("pndmp demo ros needs rclpy: install the ros extra (make demo does, on "
                       "Linux x86_64 with CPython 3.10-3.13) or source ROS 2 Jazzy",
                       "rclpy")
    ros_demo = _import("pndmp_ros.ros_demo", "ros_demo")
    print("== pndmp demo ros: four nodes as processes over DDS (loopback), driven as a user "
          "would")
    result = ros_demo(out, seed=args.seed, max_cycles=args.max_iter)
    codes = set(result["exit_codes"].values())
    print(f"results: {os.path.join(out, 'ros_demo.json')}, "
          f"{os.path.join(out, 'trajectories.png')}")
    return 0 if result["cleared"] and codes == {0} else 1
