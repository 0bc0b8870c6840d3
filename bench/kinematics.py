"""Kinematics benchmark: pndmp_kinematics beside pinocchio and PyBullet, on the Panda URDF.

Run:  .venv/bin/python bench/kinematics.py  [--configs 1000] [--waypoints 200] [--repeats 7]

One table, every candidate measured in the same run on the URDF that pybullet_data ships
(``franka_panda/panda.urdf``, chain ``panda_link0`` -> ``panda_grasptarget``, the sim
bridge's grasp link):

- install size: the package's files against pinocchio's wheels (``pin`` and every package it
  pulls in beyond numpy and scipy);
- forward kinematics per call (one configuration), per configuration on ``--configs``
  configurations at once, the Jacobian per call;
- accuracy against PyBullet (``getLinkState``) on ``--configs`` random configurations within
  the limits: largest position and orientation differences;
- inverse kinematics of a ``--waypoints`` path (0.25 m forward, a 0.3 m arc sideways, 0.2 m
  down, a ``--turn`` rad yaw turn) from the sim bridge's home pose: ours against a plain damped
  least-squares loop over pinocchio (the same step rule, tolerances and warm start from the
  previous waypoint), and the sim bridge's PyBullet IK (``solve_path_ik``) where it loads; the
  errors are the FK of the answer against the targets (our FK);
- joint velocities of the solved path (4 s): the largest change between neighbouring
  waypoints, and ``J(q) qdot`` against the path's velocity.

Timings are the best of ``--repeats`` rounds (the candidates take turns within each round),
so that other jobs on a shared machine inflate them least; ratio = ours / pinocchio (below 1
= we are faster). pinocchio is optional (``pip install pin``); without it its column is empty.
"""
from __future__ import annotations

import argparse
import importlib.metadata as metadata
import math
import os
import re
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pndmp_kinematics import (KinematicChain, matrix_to_quaternion,  # noqa: E402
                              quaternion_angle)

REST = np.array((0.0, -0.828, 0.0, -2.4712, 0.0, 1.6432, math.pi / 4))
BASE, TIP = "panda_link0", "panda_grasptarget"


def build_parser():
    """Return the command line of this benchmark (importable, so the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", type=int, default=1000,
                        help="random configurations for FK accuracy and batched FK (1000)")
    parser.add_argument("--waypoints", type=int, default=200, help="IK path length (200)")
    parser.add_argument("--turn", type=float, default=0.8, help="yaw turn along the path (rad)")
    parser.add_argument("--repeats", type=int, default=7, help="timing rounds (best is kept)")
    return parser


# --- candidates ---------------------------------------------------------------------------

class Pinocchio:
    """pinocchio's model of the same URDF, the fingers locked (the arm's 7 joints)."""

    def __init__(self, urdf):
        import pinocchio as pin

        self.pin = pin
        full = pin.buildModelFromXML(urdf)
        fingers = [full.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
        self.model = pin.buildReducedModel(full, fingers, pin.neutral(full))
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(TIP)
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()

    def fk(self, q):
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.frame)

    def fk_matrix(self, q):
        return self.fk(q).homogeneous

    def jacobian(self, q):
        pin = self.pin
        return pin.computeFrameJacobian(self.model, self.data, q, self.frame,
                                        pin.LOCAL_WORLD_ALIGNED)

    def path_ik(self, positions, orientations, q0, tol_p=1e-5, tol_r=1e-4, damping=1e-3,
                max_iter=100):
        """A plain DLS loop, warm-started waypoint to waypoint (the step rule of ours)."""
        pin = self.pin
        targets = [pin.Quaternion(o[3], o[0], o[1], o[2]).toRotationMatrix()
                   for o in orientations]
        out = np.empty((len(positions), self.model.nq))
        q = np.clip(q0, self.lower, self.upper)
        steps = 0
        eye = np.eye(6)
        for k, (p, R) in enumerate(zip(positions, targets)):
            for _ in range(max_iter + 1):
                M = self.fk(q)
                e = np.concatenate([p - M.translation, pin.log3(R @ M.rotation.T)])
                if np.linalg.norm(e[:3]) <= tol_p and np.linalg.norm(e[3:]) <= tol_r:
                    break
                J = self.jacobian(q)
                dq = J.T @ np.linalg.solve(J @ J.T + (damping ** 2 + e @ e) * eye, e)
                q = np.clip(q + dq, self.lower, self.upper)
                steps += 1
            out[k] = q
        return out, steps


class PyBulletArm:
    """PyBullet's Panda (DIRECT), for the FK reference."""

    def __init__(self, path):
        import pybullet

        self.p = pybullet
        self.client = pybullet.connect(pybullet.DIRECT)
        self.body = pybullet.loadURDF(path, useFixedBase=True, physicsClientId=self.client)
        names = [pybullet.getJointInfo(self.body, j, physicsClientId=self.client)[12].decode()
                 for j in range(pybullet.getNumJoints(self.body, physicsClientId=self.client))]
        self.link = names.index(TIP)

    def fk(self, q):
        p, c = self.p, self.client
        for j, v in enumerate(q):
            p.resetJointState(self.body, j, float(v), physicsClientId=c)
        ls = p.getLinkState(self.body, self.link, computeForwardKinematics=True,
                            physicsClientId=c)
        return np.array(ls[4]), np.array(ls[5])

    def close(self):
        self.p.disconnect(physicsClientId=self.client)


# --- measurements -------------------------------------------------------------------------

def install_size(dist_name, exclude=("numpy", "scipy")):
    """Bytes of the installed files of ``dist_name`` and of every package it requires."""
    seen = {}

    def walk(name):
        try:
            dist = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            return
        key = dist.metadata["Name"].lower().replace("_", "-")
        if key in seen or key in exclude:
            return
        seen[key] = dist
        for req in dist.requires or []:
            if "extra ==" not in req:
                walk(re.split(r"[ <>=!;\[~(]", req, maxsplit=1)[0])

    walk(dist_name)
    total = 0
    for dist in seen.values():
        for f in dist.files or []:
            path = f.locate()
            if os.path.isfile(path):
                total += os.path.getsize(path)
    return total, sorted(seen)


def package_size():
    folder = os.path.join(os.path.dirname(__file__), "..", "pndmp_kinematics")
    return sum(os.path.getsize(os.path.join(folder, f)) for f in os.listdir(folder)
               if f.endswith(".py"))


def best_of(repeats, *fns):
    """Best time (s) of each function over ``repeats`` rounds, the functions taking turns."""
    best = [math.inf] * len(fns)
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def reach_path(chain, n, turn):
    from scipy.spatial.transform import Rotation

    p0, o0 = chain.forward(REST)
    s = np.linspace(0.0, 1.0, n)
    positions = p0 + np.stack([0.25 * s, 0.3 * np.sin(np.pi * s), -0.2 * s], axis=1)
    orientations = (Rotation.from_rotvec(np.outer(s, [0.0, 0.0, turn]))
                    * Rotation.from_quat(o0)).as_quat()
    return positions, orientations


def path_errors(chain, joints, positions, orientations):
    pos, quat = chain.forward(joints)
    return (np.linalg.norm(pos - positions, axis=1).max() * 1e3,
            math.degrees(quaternion_angle(quat, orientations).max()))


def sim_bridge_ik(positions, orientations):
    """The sim bridge's PyBullet IK on the grasp scene, (seconds, joints); None if absent."""
    try:
        from pndmp_sim_bridge import GraspScene, solve_path_ik
    except ImportError:
        return None
    scene = GraspScene(seed=0)
    try:
        scene.reset_robot()
        t0 = time.perf_counter()
        joints, _ = solve_path_ik(scene, positions, orientations)
        return time.perf_counter() - t0, joints
    finally:
        scene.close()


def main(argv=None):
    args = build_parser().parse_args(argv)
    import pybullet_data

    path = os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf")
    with open(path, encoding="utf-8") as fh:
        urdf = fh.read()
    t0 = time.perf_counter()
    chain = KinematicChain.from_urdf(urdf, BASE, TIP)
    build_ours = time.perf_counter() - t0
    try:
        t0 = time.perf_counter()
        pin_arm = Pinocchio(urdf)
        build_pin = time.perf_counter() - t0
        pin_version = metadata.version("pin")
    except ImportError:
        pin_arm, build_pin, pin_version = None, math.nan, None
    pyb = PyBulletArm(path)
    Q = chain.random_configurations(args.configs, random_state=0)
    R = args.repeats
    rows = []
    nan = math.nan

    def row(name, ours, pin=nan, pyb=nan, unit="", target=""):
        rows.append((name, ours, pin, pyb, unit, target))

    own = package_size()
    pin_size, pin_dists = install_size("pin") if pin_version else (nan, [])
    row("install size (beyond numpy, scipy)", own / 1e6, pin_size / 1e6, unit="MB")
    row("build from the URDF string", build_ours * 1e3, build_pin * 1e3, unit="ms")

    def pin_pose(q):
        M = pin_arm.fk(q)
        return M.translation.copy(), pin_arm.pin.Quaternion(M.rotation).coeffs().copy()

    fns = [lambda: [chain.forward_matrix(q) for q in Q], lambda: [chain.forward(q) for q in Q],
           lambda: [pyb.fk(q) for q in Q]]
    if pin_arm:
        fns += [lambda: [pin_arm.fk_matrix(q) for q in Q], lambda: [pin_pose(q) for q in Q]]
    per = [t / len(Q) * 1e6 for t in best_of(R, *fns)] + [nan, nan]
    row("FK one call: 4x4 pose", per[0], per[3], unit="us")
    row("FK one call: position + quaternion", per[1], per[4], per[2], unit="us")
    batch = best_of(R, lambda: chain.forward(Q))[0] / len(Q) * 1e6
    row(f"FK {len(Q)} configurations at once, per config (pinocchio: 4x4 per call)",
        batch, per[3], unit="us")
    jac = best_of(R, lambda: [chain.jacobian(q) for q in Q],
                  *([lambda: [pin_arm.jacobian(q) for q in Q]] if pin_arm else []))
    row("Jacobian one call", jac[0] / len(Q) * 1e6,
        jac[1] / len(Q) * 1e6 if pin_arm else nan, unit="us")

    pos, quat = chain.forward(Q)
    ref = [pyb.fk(q) for q in Q]
    ref_p = np.array([r[0] for r in ref])
    ref_q = np.array([r[1] for r in ref])
    pin_p = pin_r = ours_vs_pin = nan
    if pin_arm:
        Tp = np.array([pin_arm.fk_matrix(q) for q in Q])
        pin_p = np.linalg.norm(Tp[:, :3, 3] - ref_p, axis=1).max()
        pin_r = quaternion_angle(matrix_to_quaternion(Tp[:, :3, :3]), ref_q).max()
        ours_vs_pin = np.abs(chain.forward_matrix(Q) - Tp).max()
    row(f"FK vs PyBullet: max position difference ({len(Q)} configs)",
        np.linalg.norm(pos - ref_p, axis=1).max(), pin_p, unit="m", target="<= 1e-6")
    row(f"FK vs PyBullet: max orientation difference ({len(Q)} configs)",
        quaternion_angle(quat, ref_q).max(), pin_r, unit="rad", target="<= 1e-5")
    row("FK vs pinocchio: max 4x4 entry difference", ours_vs_pin)

    P, Ori = reach_path(chain, args.waypoints, args.turn)
    result = chain.inverse_path(P, Ori, REST)
    ik_fns = [lambda: chain.inverse_path(P, Ori, REST)]
    pin_mm = pin_deg = pin_steps = pin_jump = nan
    if pin_arm:
        pin_joints, pin_steps = pin_arm.path_ik(P, Ori, REST)
        pin_mm, pin_deg = path_errors(chain, pin_joints, P, Ori)
        pin_jump = np.abs(np.diff(pin_joints, axis=0)).max()
        ik_fns.append(lambda: pin_arm.path_ik(P, Ori, REST))
    ik = best_of(R, *ik_fns) + [nan]
    sim = sim_bridge_ik(P, Ori)
    sim_ms = sim_mm = sim_deg = sim_jump = nan
    if sim is not None:
        sim_ms = sim[0] * 1e3
        sim_mm, sim_deg = path_errors(chain, sim[1], P, Ori)
        sim_jump = np.abs(np.diff(sim[1], axis=0)).max()
    ours_mm, ours_deg = path_errors(chain, result.positions, P, Ori)
    row(f"IK {args.waypoints}-waypoint path ({args.turn:g} rad turn)", ik[0] * 1e3,
        ik[1] * 1e3, sim_ms, unit="ms", target="<= 20")
    row("IK max position error (FK of the answer)", ours_mm, pin_mm, sim_mm, unit="mm",
        target="<= 0.1")
    row("IK max orientation error (FK of the answer)", ours_deg, pin_deg, sim_deg, unit="deg",
        target="<= 0.1")
    row("IK damped least-squares steps, whole path", result.n_iter.sum(), pin_steps)
    cold = chain.inverse_path(P, Ori, REST, warm_start=False)
    row("IK steps without the warm start (each waypoint from home)", cold.n_iter.sum())
    row("IK answer within the joint limits (1 = yes)",
        float(np.all(chain.within_limits(result.positions))))
    row("IK largest joint change between waypoints",
        np.abs(np.diff(result.positions, axis=0)).max(), pin_jump, sim_jump, unit="rad")

    times_s = np.linspace(0.0, 4.0, args.waypoints)
    res_v = chain.inverse_path(P, Ori, REST, times=times_s)
    V = res_v.velocities
    J = chain.jacobian(res_v.positions)
    v_tip = np.einsum("nij,nj->ni", J, V)[:, :3]
    v_path = np.gradient(P, times_s, axis=0)
    row("joint velocities (4 s): largest change between waypoints",
        np.abs(np.diff(V, axis=0)).max(), unit="rad/s")
    row("joint velocities: max |J qdot - path velocity|, inner waypoints",
        np.abs(v_tip[1:-1] - v_path[1:-1]).max(), unit="m/s")
    pyb.close()

    load = os.getloadavg()
    print(f"# bench/kinematics.py: Panda {BASE} -> {TIP}, {len(Q)} configurations, "
          f"{args.waypoints} waypoints, best of {R}; load average {load[0]:.2f}")
    print(f"# pinocchio: {'pin ' + pin_version if pin_version else 'not installed'}"
          + (f" ({len(pin_dists)} packages: {', '.join(pin_dists)})" if pin_dists else ""))
    print("# PyBullet: FK = resetJointState x 7 + getLinkState; IK = the sim bridge's "
          "solve_path_ik (one run)")
    widths = (74, 16, 10, 8, 9, 8, 8)
    head = ("quantity", "pndmp_kinematics", "pinocchio", "ratio", "PyBullet", "unit", "target")
    print("| " + " | ".join(f"{h:<{w}}" for h, w in zip(head, widths)) + " |")
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for name, ours, pin, pyb_value, unit, target in rows:
        ratio = ours / pin if unit in ("us", "ms", "MB") and pin and not math.isnan(pin) \
            else nan
        cells = (name, _fmt(ours), _fmt(pin), _fmt(ratio, 3), _fmt(pyb_value), unit, target)
        print("| " + " | ".join(f"{c:<{w}}" if i in (0, 5, 6) else f"{c:>{w}}"
                                for i, (c, w) in enumerate(zip(cells, widths))) + " |")
    return 0


def _fmt(value, digits=4):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    value = float(value)
    if value == 0 or 1e-3 <= abs(value) < 1e5:
        return f"{value:.{digits}g}"
    return f"{value:.2e}"


if __name__ == "__main__":
    sys.exit(main())
