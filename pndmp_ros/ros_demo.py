"""``pndmp demo ros``: the four nodes as processes over DDS, driven exactly as a user would.

The scenario is the integration test's pillar (:mod:`pndmp_sim_bridge.scenarios`): the
detector finds the bottle in the sim camera's frames; the operator publishes six arcs that
pass on one side of where a pillar will stand, labels each positive and asks ``retrain``;
``plan`` answers; an unmodelled pillar is then placed (the sim bridge's ``obstacles``
parameter) so that this first plan goes ``depth`` into it, and the loop runs: ``plan``,
``execute``, the sim bridge's rollout collides and its ``auto_mark_collisions`` sends
``mark_negative``, ``retrain``, until a rollout is collision-free. Each call and its answer is
printed as a one-line transcript; ``trajectories.png`` (top view and side view) and
``ros_demo.json`` go to the output folder; every node is stopped with SIGINT at the end.
"""
from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path


from .dds import DEMO_DOMAIN, use_loopback
from .system import NodeSystem, UserClient

__all__ = ["ros_demo", "place_pillar_into"]

SIM_PARAMETERS = {"auto_mark_collisions": True, "camera_rate": 5.0}


def place_pillar_into(plan, bottle, depth):
    """Place the pillar so that ``plan`` goes ``depth`` (m) into it, in a local scene copy.

    The sim bridge's kinematic playback is deterministic, so the pillar is placed by playing
    the plan in a scene of this process (:func:`pndmp_sim_bridge.scenarios.calibrate_pillar`),
    then sent to the node as its ``obstacles`` parameter.

    Returns
    -------
    text : str
        The ``obstacles`` parameter, ``"hx hy hz x y z"`` (m).
    center : ndarray of shape (3,)
    clearance : float
        The plan's clearance there, m (about ``-depth``).
    """
    from pndmp_sim_bridge.scenarios import PILLAR_HALF, calibrate_pillar, pillar_scene

    scene, cap = pillar_scene(cap=bottle)
    try:
        center, clearance = calibrate_pillar(scene, cap, plan.stamps - plan.stamps[0],
                                             plan.positions, depth)
    finally:
        scene.close()
    text = " ".join(f"{v:.6f}" for v in (*PILLAR_HALF, *center))
    return text, center, clearance


def ros_demo(out_dir=None, *, seed=0, depth=0.008, max_cycles=6, namespace="pndmp_demo",
             domain_id=DEMO_DOMAIN, loopback=True, stream=None, stop_times=1):
    """Run the demo; returns a dict (transcript, cycles, cleared, exit codes, timings).

    Parameters
    ----------
    out_dir : path-like, optional
        Output folder (figure, JSON, the nodes' logs and store); a temporary one when None.
    seed : int, default=0
        Seeds the operator's arcs.
    depth : float, default=0.008
        How deep the first plan goes into the pillar, m.
    max_cycles : int, default=6
        plan -> execute -> mark -> retrain rounds allowed.
    namespace : str, default="pndmp_demo"
    domain_id : int, default=DEMO_DOMAIN
        ``ROS_DOMAIN_ID`` of the demo (with ``loopback``).
    loopback : bool, default=True
        Confine DDS to loopback on ``domain_id`` first (:func:`pndmp_ros.dds.use_loopback`);
        False keeps the environment as it is (the tests set it up themselves).
    stream : file-like, optional
        Where the transcript goes (default stdout).
    stop_times : int, default=1
        SIGINTs sent to each node at the end.
    """
    from pndmp_sim_bridge.scenarios import pillar_arcs, pillar_task

    stream = sys.stdout if stream is None else stream
    out = Path(tempfile.mkdtemp(prefix="pndmp_ros_demo_") if out_dir is None else out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if (out / "data").exists():         # a demo starts from an empty store
        shutil.rmtree(out / "data")
    if loopback:
        use_loopback(domain_id)
    t0 = time.monotonic()
    transcript = []

    def say(line):
        transcript.append(line)
        print(line, file=stream, flush=True)

    say(f"ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID', '0')}, DDS profile "
        f"{os.path.basename(os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', '(none)'))}, "
        f"discovery {os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET')}")
    system = NodeSystem(namespace, out / "data", {"sim_bridge": SIM_PARAMETERS})
    client = None
    result = {"namespace": namespace, "seed": seed, "depth": depth, "cycles": []}
    try:
        system.wait_ready(timeout=90)
        say(f"started {', '.join(f'{n} (pid {p.proc.pid})' for n, p in system.processes.items())}"
            f" in /{namespace}: ready after {time.monotonic() - t0:.1f} s")
        client = UserClient(namespace)
        bottle = client.bottle_position()
        say(f"bottle_pose (detector, from the sim camera): "
            f"({bottle[0]:.3f}, {bottle[1]:.3f}, {bottle[2]:.3f}) m")
        start, goal = pillar_task(bottle)
        demos = pillar_arcs(start, goal, seed)
        for k, (t, p) in enumerate(demos):
            client.publish_demonstration(t, p, stamp=10.0 + k)
            answer = client.label(True)
            if not answer.success:
                raise RuntimeError(f"label_demonstration refused: {answer.message}")
            say(f"demonstrations <- arc {k + 1} ({len(t)} poses, {t[-1]:.1f} s); "
                f"label_demonstration(true): {answer.message}")
        answer = client.retrain()
        say(f"retrain: {answer.message}")
        if not answer.success:
            raise RuntimeError(f"retrain failed: {answer.message}")
        models = 1
        _wait_installed(system, models)
        client.wait(lambda: len(client.plan(start, goal).positions) > 0, 30, "the first model")
        first = client.plan(start, goal)
        say(f"plan: {len(first.positions)} poses, {first.stamps[-1] - first.stamps[0]:.2f} s")
        text, center, clearance = place_pillar_into(first, bottle, depth)
        set_result = client.set_parameter("sim_bridge", "obstacles", text)
        if not set_result.successful:
            raise RuntimeError(f"sim_bridge refused the obstacle: {set_result.reason}")
        say(f"sim_bridge obstacles := '{text}' (an unmodelled pillar; the plan goes "
            f"{-clearance * 1000:.1f} mm into it)")
        plans, rollouts = [], []
        for cycle in range(1, max_cycles + 1):
            plan = client.plan(start, goal)
            plans.append(plan)
            marks = client.count("mark_negative")
            rollout = client.execute(plan, stamp=100.0 * cycle)
            rollouts.append(rollout)
            row = {"cycle": cycle, "poses": len(plan.positions), "collided": rollout.collided,
                   "depth_mm": rollout.depth * 1000, "contacts": len(rollout.contacts)}
            if not rollout.collided:
                say(f"[{cycle}] plan: {len(plan.positions)} poses; execute: clear "
                    "(no contact)")
                result["cycles"].append(row)
                break
            say(f"[{cycle}] plan: {len(plan.positions)} poses; execute: collided, "
                f"{len(rollout.contacts)} contacts, up to {rollout.depth * 1000:.2f} mm deep")
            client.wait(lambda: client.count("mark_negative") > marks, 30, "mark_negative")
            labels = client.wait_negatives(cycle)
            say(f"[{cycle}] mark_negative (sim bridge, auto_mark_collisions): the collector "
                f"stores rollout {max(labels)} as negative")
            answer = client.retrain()
            row["retrain"] = answer.message
            result["cycles"].append(row)
            say(f"[{cycle}] retrain: {answer.message}")
            if not answer.success:
                raise RuntimeError(f"retrain failed: {answer.message}")
            models += 1
            _wait_installed(system, models)
        result["cleared"] = bool(rollouts) and not rollouts[-1].collided
        result["pillar_center"] = center.tolist()
        try:
            from pndmp_sim_bridge.scenarios import plot_pillar_runs

            figure = plot_pillar_runs(out / "trajectories.png", demos,
                                      [p.positions for p in plans],
                                      [r.collided for r in rollouts], center,
                                      title="pndmp demo ros: plans over DDS until the "
                                            "rollout clears the pillar (paths: the grasp "
                                            "target; the open hand reaches ~10 cm to -y)")
            say(f"figure: {figure}")
        except ImportError as exc:              # matplotlib is the plot extra
            say(f"no figure ({exc})")
    finally:
        if client is not None:
            client.close()
        codes = system.stop(times=stop_times)
        system.kill()
    result["exit_codes"] = codes
    result["outputs"] = {n: str(p.log_path) for n, p in system.processes.items()}
    result["seconds"] = time.monotonic() - t0
    say(f"SIGINT x{stop_times} to every node: exit codes "
        + ", ".join(f"{n} {c}" for n, c in codes.items()))
    say(f"{'cleared' if result['cleared'] else 'NOT cleared'} after "
        f"{len(result['cycles'])} cycle(s), {result['seconds']:.1f} s; logs in "
        f"{system.log_dir}")
    result["transcript"] = transcript
    with open(out / "ros_demo.json", "w", encoding="utf-8") as fh:
        json.dump(result, fh, indent=2)
    return result


def _wait_installed(system, version, timeout=30.0):
    """Wait until the trajectory server logged that it installed model ``version``.

    The collector answers ``retrain`` once the model (and its stored contacts, the
    ``constraints``) are saved and published; the server gets them over DDS a few
    milliseconds later, and a ``plan`` called in between would still use the old ones. A user
    sees the server's log lines; the demo waits for them.
    """
    server = system.processes["trajectory_server"]
    if not (server.wait_for(rf"model {version} installed", timeout)
            and server.wait_for(rf"constraints of retrain {version}:", timeout)):
        raise RuntimeError(f"the trajectory server did not install model {version} within "
                           f"{timeout:g} s:\n{server.output}")
