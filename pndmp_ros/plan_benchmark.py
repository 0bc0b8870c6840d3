"""The ``plan`` service: round trip over loopback DDS against the rclpy serialisation floor.

Run:  python3 bench/ros_plan.py  [--n 500] [--n-points 0] [--duration 0]
                                 [--server-executor single|multi]
                                 [--client-wait spin_once|spin_until_future_complete]
(this module holds the code because rclpy is imported only inside ``pndmp_ros``)

With a ROS 2 Jazzy setup sourced (rclpy importable) it starts the trajectory server as its own
process (``python -m pndmp_ros.trajectory_server``, a fresh namespace, the model below), calls
``plan`` ``--n`` times from a client node in this process, and prints one table, all measured
in this run:

- round trip: ``call_async`` to the answer, in the client;
- the same round trip to a second server process that answers one prebuilt response and does
  nothing else (:func:`prebuilt_server`): what rclpy and DDS alone cost, the best any server
  written with rclpy can do;
- ``handle_plan`` of :class:`TrajectoryServerCore` (plan + response build), in this process,
  with the rclpy factory's fast path and with the generic per-message factory;
- the Path build alone (``arrays_to_path``), fast path and generic;
- ``handle_plan`` (fast path) with a model that has a lambda path, fixed at lambda 0.5 and
  guarded with 0, 10 and 50 stored contacts, every request new to the server (a table of its
  own, ratios against the fixed ``handle_plan``: issue 17 asks for at most 3x), each with a
  warm model and on the first request after a new model (:class:`FirstRequest`: a fresh copy
  of the model per request, its caches empty, as after every retrain of the DAgger loop);
- the floor no server can beat: rclpy ``serialize_message`` + ``deserialize_message`` of the
  same response (and each alone).

Every measure runs in blocks of 25 samples in turn until each has ``--n`` (so all rows see the
same machine). Ratios are against the floor's p50. Before that (and also without ROS) it prints
how many poses a plan has for several ``n_points`` and ``duration`` (the settling tail adds
poses at the same step). The model: PNDMP (4 components, seed 0) fitted on 6 seeded synthetic
reaches of 200 samples over 2 s. Without rclpy it prints why the ROS part is skipped and exits 0.
"""
from __future__ import annotations

import argparse
import gc
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

from pndmp_core.model_io import dumps_model
from pndmp_core.pndmp import PNDMP
from pndmp_ros._logic import TrajectoryServerCore
from pndmp_ros.dds import use_loopback

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

START = np.array([0.4, -0.2, 0.3])
GOAL = np.array([0.5, 0.2, 0.2])
BENCH_DOMAIN = 58  # ROS_DOMAIN_ID of the benchmark when the caller set none (loopback)
SEED = 0
BLOCK = 25          # samples of one measure in a row (see ros_table)


class _Quiet:
    """A logger that drops everything (the per-request info line is not what is measured)."""

    def info(self, *args, **kwargs):
        pass

    debug = warning = error = info


def _demos(seed=SEED, n=200, duration=2.0, count=6):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration, n)
    s = t / duration
    out = []
    for _ in range(count):
        p = START + (GOAL - START) * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
        p[:, 2] += rng.uniform(0.06, 0.12) * np.sin(np.pi * s)
        p[:, 0] += rng.uniform(-0.02, 0.02) * np.sin(2 * np.pi * s)
        out.append((t, p))
    return out


def _stats(seconds):
    ms = np.asarray(seconds) * 1e3
    return float(np.percentile(ms, 50)), float(np.percentile(ms, 99)), float(ms.max())


def poses_table(model):
    """Print the number of poses of a plan for several n_points and durations."""
    print("poses per plan (n_points, duration -> poses; 0 = the model's)")
    print(f"{'n_points':>9} | " + " | ".join(f"duration {d:>4} s" for d in ("0", "1", "2", "4")))
    for n_points in (0, 50, 100, 200, 400):
        row = []
        for duration in (0.0, 1.0, 2.0, 4.0):
            core = TrajectoryServerCore(None, negative_weight=0.0, duration=duration,
                                        n_points=n_points, log=_Quiet())
            core.set_model(model)
            row.append(len(core.plan(START, GOAL).times))
        print(f"{n_points:>9} | " + " | ".join(f"{v:>15}" for v in row))
    print(f"(the model: n_points {model.n_points}, duration {model.duration_:.2f} s)")
    print()


def guard_model():
    """Fit the guard's model: the benchmark's positives plus one negative (the arc 3 cm down)."""
    positives = _demos()
    t, p = positives[2]
    negative = (t, p - np.outer(np.sin(np.pi * t / t[-1]), [0.0, 0.0, 0.03]))
    return PNDMP(n_components=4, negative_weight=0.5, random_state=SEED, n_path_steps=1,
                 trust_region=None).fit(positives, [negative])


def guard_core(factory, model, mode, n_contacts):
    """Build a server core on ``model`` in ``mode`` with ``n_contacts`` stored contacts.

    The contacts lie under the middle of the lambda = 0 plan (30-60 % of it, where a detour
    can lift): normals -z, depth 4 mm, the collector's 3 mm margin.
    """
    from pndmp_core.dagger import StoredContacts

    core = TrajectoryServerCore(factory, negative_weight=0.5, plan_mode=mode, log=_Quiet())
    core.set_model(model)
    if n_contacts:
        first = model.generate(START, GOAL, negative_weight=0.0)
        p0 = first.position[:first.end_index + 1]          # up to x = 1
        idx = np.linspace(0.3 * len(p0), 0.6 * len(p0), n_contacts).astype(int)
        core.contacts = StoredContacts(p0[idx], np.tile([0.0, 0.0, -1.0], (n_contacts, 1)),
                                       np.full(n_contacts, 0.004), margin=0.003)
    return core


class FirstRequest:
    """A ``handle_plan`` measure on the first request after a model is (re)installed.

    :meth:`prepare` (not timed) installs a fresh copy of the model in ``core``, built from its
    dict as the server builds a model that arrives on the model topic, so that the request
    finds every cache of the model empty (forcings, conditioners, the lambda path's
    parameters, the guard's spread); calling the instance then times what that first request
    costs. The copies are made ahead (:data:`BLOCK` at a time), so that building them is not
    measured.
    """

    def __init__(self, core, model, request, now):
        self.core = core
        self._blueprint = model.to_dict()
        self._request = request
        self._now = now
        self._spare = []

    def prepare(self):
        """Install a fresh copy of the model (and forget the guard's remembered choices)."""
        if not self._spare:
            self._spare = [PNDMP.from_dict(self._blueprint) for _ in range(BLOCK)]
        self.core.set_model(self._spare.pop())
        self.core._guard_cache.clear()

    def __call__(self):
        """Answer the request (the measured part)."""
        return self.core.handle_plan(self._request, self._now)


class Install:
    """A measure: ``core.set_model`` of a fresh copy of ``model`` (the copy made ahead).

    A guarded server computes its guard's grid forcing there
    (:meth:`pndmp_core.pndmp.PNDMP.precompute_forcing`): this is where that cost goes.
    """

    def __init__(self, core, model):
        self.core = core
        self._blueprint = model.to_dict()
        self._spare = []
        self._next = None

    def prepare(self):
        """Make the next copy (not timed)."""
        if not self._spare:
            self._spare = [PNDMP.from_dict(self._blueprint) for _ in range(BLOCK)]
        self._next = self._spare.pop()

    def __call__(self):
        """Install it (the measured part)."""
        return self.core.set_model(self._next)


def guard_table(repeats=50):
    """Print ``TrajectoryServerCore.plan`` times: fixed vs guarded with 0, 10, 50 contacts.

    The model has a lambda path (the benchmark's positives plus one negative: the middle arc
    pushed 3 cm down); the stored contacts lie along the lambda = 0 plan's first half (normals
    -z, depth 4 mm, the collector's 3 mm margin), so every one is near the request. Plain
    ``plan`` (no message building): the guard's cost is the line search's plans. The rows
    "new model" install a fresh copy of the model (from its dict) before each request (not
    timed).
    """
    model = guard_model()
    blueprint = model.to_dict()
    rows = [("fixed (negative_weight 0.5)", "fixed", 0, True)]
    rows += [(f"guarded, {k} contacts, {'new' if cold else 'repeated'} request", "guarded",
              k, cold) for k in (0, 10, 50) for cold in (True, False)]
    rows += [(f"{'fixed' if mode == 'fixed' else f'guarded, {k} contacts'}, new model",
              mode, k, "model") for mode, k in (("fixed", 0), ("guarded", 10), ("guarded", 50))]
    print(f"plan (TrajectoryServerCore.plan, {repeats} requests each), model with a lambda "
          "path")
    print(f"{'mode':<42} | {'p50 ms':>7} | {'p99 ms':>7} | {'lambda':>6} | "
          f"{'p50 / fixed':>11}")
    print("-" * 86)
    base = None
    for name, mode, k, cold in rows:
        core = guard_core(None, model, mode, k)
        samples = []
        for _ in range(repeats):
            if cold == "model":                  # the first request after a new model
                core.set_model(PNDMP.from_dict(blueprint))
            if cold:
                core._guard_cache.clear()        # every request new to the server
            t0 = time.perf_counter()
            result = core.plan(START, GOAL)
            samples.append(time.perf_counter() - t0)
        p50, p99, _ = _stats(samples)
        base = p50 if base is None else base
        lam = result.message.split("negative_weight ")[1].split()[0]
        print(f"{name:<42} | {p50:7.2f} | {p99:7.2f} | {lam:>6} | {p50 / base:11.2f}")
    print()


def _wait_for(predicate, timeout):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def _request(GetPlan):
    request = GetPlan.Request()
    p, g = request.start.pose.position, request.goal.pose.position
    p.x, p.y, p.z = (float(v) for v in START)
    g.x, g.y, g.z = (float(v) for v in GOAL)
    return request


def prebuilt_server(cdr_path, namespace):
    """Serve ``plan`` by answering every request with one prebuilt response (a baseline).

    The response is read from ``cdr_path`` (CDR of a ``nav_msgs/srv/GetPlan_Response``) once;
    the node does nothing per request but hand it back, so its round trip is what rclpy and
    DDS cost for this Path on this machine, with a server that takes no time.
    """
    import rclpy
    from nav_msgs.srv import GetPlan
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.serialization import deserialize_message

    with open(cdr_path, "rb") as fh:
        response = deserialize_message(fh.read(), GetPlan.Response)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    rclpy.init()
    node = rclpy.create_node("pndmp_bench_prebuilt", namespace=namespace)
    executor = SingleThreadedExecutor()
    try:
        node.create_service(GetPlan, "plan", lambda request, unused: response)
        executor.add_node(node)
        gc.freeze()
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def trajectory_server(executor, ros_args):
    """Run the trajectory server node with a single- or multi-threaded executor."""
    from functools import partial

    from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor

    from pndmp_ros._node import spin_node
    from pndmp_ros.trajectory_server import TrajectoryServer

    make = SingleThreadedExecutor if executor == "single" else partial(
        MultiThreadedExecutor, num_threads=3)
    return spin_node(TrajectoryServer, make, [sys.argv[0]] + list(ros_args))


def _stop(process):
    os.killpg(os.getpgid(process.pid), signal.SIGINT)
    try:
        return process.wait(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(os.getpgid(process.pid), signal.SIGKILL)
        return process.wait()


def ros_table(model, model_path, args):
    """Start the servers, measure, print the table; returns the trajectory server's exit code."""
    import rclpy
    from nav_msgs.srv import GetPlan
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.serialization import deserialize_message, serialize_message

    from pndmp_ros import conversions as cv
    from pndmp_ros._node import message_type, rclpy_factory
    from pndmp_ros.conversions import MessageFactory

    ns = f"/pndmp_bench_{os.getpid()}"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [ROOT] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    request = _request(GetPlan)
    fast = rclpy_factory()
    core = TrajectoryServerCore(fast, negative_weight=0.0, duration=args.duration,
                                n_points=args.n_points, log=_Quiet())
    core.set_model(model)
    response = core.handle_plan(request, 1.7e9)
    data = serialize_message(response)
    cdr_path = os.path.join(os.path.dirname(model_path), "response.cdr")
    with open(cdr_path, "wb") as fh:
        fh.write(data)
    server = subprocess.Popen(
        [sys.executable, "-m", "pndmp_ros.plan_benchmark", "--trajectory-server",
         args.server_executor, "--ros-args", "-r",
         f"__ns:={ns}", "-p", f"model_path:={model_path}", "-p", f"n_points:={args.n_points}",
         "-p", f"duration:={float(args.duration)}", "-p", "negative_weight:=0.0",
         "--log-level", "warn"],
        env=env, start_new_session=True)
    prebuilt = subprocess.Popen(
        [sys.executable, "-m", "pndmp_ros.plan_benchmark", "--prebuilt-server", cdr_path,
         f"{ns}_prebuilt"], env=env, start_new_session=True)
    rclpy.init()
    node = rclpy.create_node("pndmp_bench_client")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        def caller(service):
            client = node.create_client(GetPlan, service)
            if not client.wait_for_service(timeout_sec=60.0):
                raise RuntimeError(f"no server offered {service} within 60 s")

            def call():
                # spin_once until done, not spin_until_future_complete: in rclpy 7.1 (Jazzy)
                # each spin_until_future_complete leaves its future's done-callback tasks in
                # the executor, never cleaned while work is pending, so every later call
                # spins once more per stale task (3 more per request here: the round trip
                # doubled over 600 requests when measured)
                future = client.call_async(request)
                if args.client_wait == "spin_until_future_complete":
                    executor.spin_until_future_complete(future, timeout_sec=10.0)
                deadline = time.monotonic() + 10.0
                while not future.done():
                    if time.monotonic() > deadline:
                        raise RuntimeError(f"a request to {service} timed out (10 s)")
                    executor.spin_once(timeout_sec=1.0)
                return future.result()
            return call

        call = caller(f"{ns}/plan")
        call_prebuilt = caller(f"{ns}_prebuilt/plan")
        if not _wait_for(lambda: len(call().plan.poses) > 0, 30.0):
            raise RuntimeError("the server answered empty plans for 30 s (model not loaded)")
        sizes = []
        now = 1.7e9
        measures = {
            "round trip (client, other process)": lambda: sizes.append(len(call().plan.poses)),
            "round trip, server answering prebuilt": call_prebuilt,
        }
        generic = MessageFactory(message_type, sequences="array")
        for name, factory in (("fast", fast), ("generic", generic)):
            in_process = TrajectoryServerCore(
                factory, negative_weight=0.0, duration=args.duration, n_points=args.n_points,
                log=_Quiet())
            in_process.set_model(model)
            result = in_process.plan(START, GOAL)
            measures[f"handle_plan, {name} factory"] = (
                lambda c=in_process: c.handle_plan(request, now))
            measures[f"Path build only, {name} factory"] = (
                lambda f=factory, r=result: cv.arrays_to_path(
                    f, r.times, r.positions, frame_id="world", stamp=now,
                    orientations=r.orientation))
        # the guard in handle_plan (issue 17, section 3): the lambda-path model, fixed at 0.5
        # against guarded with 0, 10, 50 stored contacts, every request new to the server
        guarded = guard_model()
        for mode, k in (("fixed", 0), ("guarded", 0), ("guarded", 10), ("guarded", 50)):
            c = guard_core(fast, guarded, mode, k)

            def handle(c=c):
                c._guard_cache.clear()
                return c.handle_plan(request, now)
            measures[_guard_row(mode, k)] = handle
        # ... and the first request after a new model (every plan of the ROS DAgger loop:
        # retrain -> plan -> execute): a fresh copy of the model per request, caches empty
        for mode, k in (("fixed", 0), ("guarded", 0), ("guarded", 10), ("guarded", 50)):
            measures[_guard_row(mode, k, cold=True)] = FirstRequest(
                guard_core(fast, guarded, mode, k), guarded, request, now)
        # ... whose line search forcing a guarded server computes when the model arrives
        for mode in ("fixed", "guarded"):
            measures[f"install {mode}"] = Install(guard_core(fast, guarded, mode, 10), guarded)
        response_type = type(response)
        measures["serialise (rclpy)"] = lambda: serialize_message(response)
        measures["deserialise (rclpy)"] = lambda: deserialize_message(data, response_type)
        measures["floor"] = lambda: deserialize_message(serialize_message(response),
                                                        response_type)
        for fn in measures.values():                            # warm-up
            for _ in range(20):
                getattr(fn, "prepare", _nothing)()
                fn()
        gc.freeze()                     # as spin_node does in the server, before spinning
        rows = {name: [] for name in measures}
        # in blocks: BLOCK samples of each measure in turn, until each has --n, so that every
        # row sees the same machine (a shared machine's speed drifts by 2x over minutes) while
        # each measure still runs back to back, as a server answering a stream of requests does
        for start in range(0, args.n, BLOCK):
            for name, fn in measures.items():
                samples = rows[name]
                prepare = getattr(fn, "prepare", _nothing)     # not timed
                for _ in range(min(BLOCK, args.n - start)):
                    prepare()
                    t0 = time.perf_counter()
                    fn()
                    samples.append(time.perf_counter() - t0)
        floor = rows.pop("floor")
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        _stop(prebuilt)
        server_rc = _stop(server)

    floor_p50 = _stats(floor)[0]
    from rclpy.utilities import get_rmw_implementation_identifier

    from ._node import rclpy_factory

    print(f"plan service, {args.n} requests, {min(sizes)}-{max(sizes)} poses per plan "
          f"({len(data)} bytes CDR), loopback DDS ({get_rmw_implementation_identifier()}, "
          f"ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID')}); Path built by "
          f"{'slots' if rclpy_factory().builds_by_slots else 'properties'}")
    print(f"{'measure':<38} | {'p50 ms':>7} | {'p99 ms':>7} | {'max ms':>7} | "
          f"{'p50 / floor':>11}")
    print("-" * 82)
    guard_rows = {name: rows.pop(name) for name in list(rows) if name.startswith("guard ")}
    install_rows = {name: rows.pop(name) for name in list(rows) if name.startswith("install ")}
    table = list(rows.items()) + [("floor: serialise + deserialise", floor)]
    for name, values in table:
        p50, p99, top = _stats(values)
        print(f"{name:<38} | {p50:7.2f} | {p99:7.2f} | {top:7.2f} | {p50 / floor_p50:11.2f}")
    print()
    handle = _stats(rows.get("handle_plan, fast factory", [0.0]))[0]
    round_trip = _stats(rows["round trip (client, other process)"])[0]
    baseline = _stats(rows["round trip, server answering prebuilt"])[0]
    print(f"targets (issue 11): handle_plan <= 3 ms for ~400 poses: {handle:.2f} ms; round trip "
          f"p50 <= 1.5 x floor: {round_trip / floor_p50:.2f} x (a server answering a prebuilt "
          f"Path: {baseline / floor_p50:.2f} x)")
    guard_handle_table(guard_rows)
    fixed_install = _stats(install_rows["install fixed"])[0]
    print("model install (TrajectoryServerCore.set_model of a fresh copy of the lambda-path "
          "model; a guarded server computes its grid forcing there)")
    for name, values in install_rows.items():
        p50, p99, top = _stats(values)
        print(f"{name + ' server':<50} | {p50:7.2f} | {p99:7.2f} | {top:7.2f} | "
              f"+{p50 - fixed_install:6.2f} ms")
    print()
    print(f"trajectory server executor: {args.server_executor}; client waits with "
          f"{args.client_wait}; server exit code after SIGINT: {server_rc}")
    return server_rc


def _nothing():
    """Do nothing (the preparation of a measure that needs none)."""


def _guard_row(mode, n_contacts, cold=False):
    name = ("guard handle_plan, fixed 0.5" if mode == "fixed"
            else f"guard handle_plan, guarded, {n_contacts} contacts")
    return name + (", new model" if cold else "")


def guard_handle_table(rows):
    """Print guarded ``handle_plan`` against fixed ``handle_plan`` (measured in one run).

    Two rows per measure: a warm model (every request new to the server, the model's caches
    full) and the first request after a new model (:class:`FirstRequest`); ratios against
    the warm fixed ``handle_plan`` and against the fixed one of the same kind.
    """
    fixed = _stats(rows[_guard_row("fixed", 0)])[0]
    fixed_cold = _stats(rows[_guard_row("fixed", 0, cold=True)])[0]
    print("handle_plan (fast factory) with the lambda-path model: fixed at 0.5 against "
          "guarded, every request new, the model warm or new for the request (issue 17, "
          "section 3: guarded within 3x of fixed)")
    print(f"{'measure':<50} | {'p50 ms':>7} | {'p99 ms':>7} | {'max ms':>7} | "
          f"{'/ fixed':>7} | {'/ fixed, same kind':>18}")
    print("-" * 114)
    worst = worst_cold = 0.0
    for name, values in rows.items():
        p50, p99, top = _stats(values)
        cold = name.endswith(", new model")
        same = p50 / (fixed_cold if cold else fixed)
        if cold:
            worst_cold = max(worst_cold, p50 / fixed)
        else:
            worst = max(worst, p50 / fixed)
        print(f"{name[len('guard '):]:<50} | {p50:7.2f} | {p99:7.2f} | {top:7.2f} | "
              f"{p50 / fixed:7.2f} | {same:18.2f}")
    print(f"target (issue 17): guarded handle_plan p50 <= 3 x fixed: worst {worst:.2f} x "
          f"(warm model), {worst_cold:.2f} x (new model, against the warm fixed one)")
    print()


def build_parser():
    """Return the command line of this benchmark (importable, so the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=500, help="requests (default 500)")
    parser.add_argument("--n-points", type=int, default=0,
                        help="the server's n_points parameter (0: the model's)")
    parser.add_argument("--duration", type=float, default=0.0,
                        help="the server's duration parameter, s (0: the model's)")
    parser.add_argument("--server-executor", choices=("single", "multi"), default="single",
                        help="the trajectory server's executor: single (its main's) or "
                             "multi (MultiThreadedExecutor, 3 threads); default single")
    parser.add_argument("--client-wait", choices=("spin_once", "spin_until_future_complete"),
                        default="spin_once",
                        help="how the client waits for an answer (default spin_once; "
                             "spin_until_future_complete shows rclpy 7.1's stale tasks)")
    parser.add_argument("--trajectory-server", choices=("single", "multi"),
                        help=argparse.SUPPRESS)     # run the server node, by this script
    parser.add_argument("--prebuilt-server", nargs=2, metavar=("CDR_FILE", "NAMESPACE"),
                        help=argparse.SUPPRESS)     # the baseline server, run by this script
    return parser


def main(argv=None):
    args, ros_args = build_parser().parse_known_args(argv)
    if args.trajectory_server:
        return trajectory_server(args.trajectory_server, ros_args)
    if ros_args:
        build_parser().error(f"unrecognized arguments: {' '.join(ros_args)}")
    if args.prebuilt_server:
        return prebuilt_server(*args.prebuilt_server)
    if os.environ.get("ROS_DOMAIN_ID") is None or "FASTRTPS_DEFAULT_PROFILES_FILE" not in \
            os.environ:
        use_loopback(BENCH_DOMAIN)      # the server and prebuilt processes inherit it
    print(f"load average (1, 5, 15 min): {' '.join(f'{v:.2f}' for v in os.getloadavg())}; "
          f"seed {SEED}")
    model = PNDMP(n_components=4, negative_weight=0.0, random_state=SEED).fit(_demos())
    poses_table(model)
    guard_table()
    try:
        import rclpy  # noqa: F401
    except ImportError as exc:
        print(f"ROS part skipped: rclpy is not importable ({exc}); source a ROS 2 Jazzy "
              f"setup and run with its python3")
        return 0
    with tempfile.TemporaryDirectory(prefix="pndmp_bench_") as folder:
        model_path = os.path.join(folder, "model.json")
        with open(model_path, "w", encoding="utf-8") as fh:
            fh.write(dumps_model(model))
        json.loads(open(model_path, encoding="utf-8").read())
        rc = ros_table(model, model_path, args)
    print(f"load average after (1, 5, 15 min): "
          f"{' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0 if rc == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
