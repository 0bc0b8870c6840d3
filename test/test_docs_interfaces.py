"""docs/ros-interfaces.md lists every endpoint, timer and parameter the code declares.

The code's tables are read from the source with :mod:`ast`, without importing anything:
``ENDPOINTS`` and ``TIMERS`` of ``pndmp_ros/_logic/wiring.py`` and the
``DeclareLaunchArgument`` calls of ``launch/*.launch.py`` (so the test runs where rclpy and
launch are missing, and it never loads them); ``PARAMETERS`` is imported from
``pndmp_ros/parameters.py``, which needs no ROS (its target-loop entries are generated).

The page has one ``## `node``` section per node, each with two Markdown tables:

- endpoints: ``| name | kind | type | QoS | direction | what it does |``, kind ``publisher``,
  ``subscription``, ``service`` or ``timer``, the type and the QoS profile in backticks
  (``services default`` for a service);
- parameters: ``| name | type | default | range | run time | what |``, the ROS parameter type
  (``bool``, ``integer``, ``double``, ``string``, ``double[]``), the default as JSON in
  backticks, the range as ``[low, high]``, run time ``yes`` or ``no``.

and the section ``## Launch files`` has a table of arguments after each launch file's name.
A row that the code does not have fails too: the page must not describe what is gone.
"""
import ast
import glob
import json
import os
import re

import pytest

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
DOC = os.path.join(ROOT, "docs", "ros-interfaces.md")
WIRING = os.path.join(ROOT, "pndmp_ros", "_logic", "wiring.py")
PARAMETERS = os.path.join(ROOT, "pndmp_ros", "parameters.py")
KINDS = {"pub": "publisher", "sub": "subscription", "srv": "service", "timer": "timer"}


# --------------------------------------------------------------------------- the code's tables

def _module(path):
    with open(path, encoding="utf-8") as fh:
        return ast.parse(fh.read(), path)


class _Evaluator:
    """Evaluate the literal expressions of a module's tables (no import, no exec).

    Understands constants, tuples, lists, dicts, unary and binary arithmetic, ``list(...)``
    and ``tuple(...)``, names bound at module level, and calls of the module's dataclasses
    (``Endpoint(...)``, ``ParamSpec(...)``), which become dicts of their fields with the
    class's defaults filled in.
    """

    _BINOPS = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
               ast.Mult: lambda a, b: a * b, ast.Pow: lambda a, b: a ** b}

    def __init__(self, tree):
        self.assigned = {}
        self.classes = {}
        for node in tree.body:
            if isinstance(node, ast.Assign) and len(node.targets) == 1 \
                    and isinstance(node.targets[0], ast.Name):
                self.assigned[node.targets[0].id] = node.value
            elif isinstance(node, ast.ClassDef):
                fields = [(s.target.id, s.value) for s in node.body
                          if isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name)]
                if fields:
                    self.classes[node.name] = fields

    def name(self, name):
        return self.eval(self.assigned[name])

    def eval(self, node):
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, (ast.Tuple, ast.List)):
            values = [self.eval(e) for e in node.elts]
            return tuple(values) if isinstance(node, ast.Tuple) else values
        if isinstance(node, ast.Dict):
            return {self.eval(k): self.eval(v) for k, v in zip(node.keys, node.values)}
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -self.eval(node.operand)
        if isinstance(node, ast.BinOp) and type(node.op) in self._BINOPS:
            return self._BINOPS[type(node.op)](self.eval(node.left), self.eval(node.right))
        if isinstance(node, ast.Name) and node.id in self.assigned:
            return self.name(node.id)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            if node.func.id in ("list", "tuple") and len(node.args) == 1:
                return (list if node.func.id == "list" else tuple)(self.eval(node.args[0]))
            if node.func.id in self.classes:
                fields = self.classes[node.func.id]
                out = {name: (None if default is None else self.eval(default))
                       for name, default in fields}
                for (name, _), arg in zip(fields, node.args):
                    out[name] = self.eval(arg)
                for kw in node.keywords:
                    out[kw.arg] = self.eval(kw.value)
                return out
        raise ValueError(f"cannot read {ast.dump(node)[:120]} at line {node.lineno}: extend "
                         f"test/test_docs_interfaces.py's _Evaluator")


def code_endpoints():
    """``{node: {(kind, name): (type, qos)}}`` from ENDPOINTS and TIMERS (kind "timer")."""
    ev = _Evaluator(_module(WIRING))
    out = {}
    for node, endpoints in ev.name("ENDPOINTS").items():
        out[node] = {(KINDS[e["kind"]], e["name"]): (e["type"], e["qos"]) for e in endpoints}
    for node, timers in ev.name("TIMERS").items():
        for t in timers:
            out[node][("timer", t["name"])] = ("", t["rate_parameter"])
    return out


def code_parameters():
    """``{node: {name: spec dict}}`` from PARAMETERS.

    Imported, not read: ``pndmp_ros.parameters`` needs no ROS, and the collector's
    ``target_*`` entries are generated from ``pndmp_core.dagger.TargetLoopSettings``.
    """
    import dataclasses

    from pndmp_ros.parameters import PARAMETERS as table

    return {node: {s.name: dataclasses.asdict(s) for s in specs} for node, specs in table.items()}


def code_launch_arguments():
    """``{file name: [argument names]}`` of the DeclareLaunchArgument calls in launch/."""
    out = {}
    for path in sorted(glob.glob(os.path.join(ROOT, "launch", "*.launch.py"))):
        names = []
        for node in ast.walk(_module(path)):
            if isinstance(node, ast.Call) and getattr(node.func, "id", "") == \
                    "DeclareLaunchArgument" and node.args \
                    and isinstance(node.args[0], ast.Constant):
                names.append(node.args[0].value)
        out[os.path.basename(path)] = names
    return out


def ros_type(value):
    """The ROS 2 parameter type a default declares."""
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "double"
    if isinstance(value, str):
        return "string"
    if isinstance(value, (list, tuple)) and value:
        inner = {ros_type(v) for v in value}
        if len(inner) == 1:
            return inner.pop() + "[]"
    raise ValueError(f"no ROS parameter type for the default {value!r}")


# --------------------------------------------------------------------------- the page's tables

def _cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def tables(text):
    """The Markdown tables of ``text``: lists of ``{header: cell}`` rows, in order."""
    found, lines = [], text.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].lstrip().startswith("|") and i + 1 < len(lines) \
                and re.match(r"^\s*\|[\s:|-]+\|\s*$", lines[i + 1]):
            header = [h.lower() for h in _cells(lines[i])]
            rows, i = [], i + 2
            while i < len(lines) and lines[i].lstrip().startswith("|"):
                cells = _cells(lines[i])
                assert len(cells) == len(header), \
                    f"docs/ros-interfaces.md: a row has {len(cells)} cells, its table " \
                    f"{len(header)}: {lines[i]!r}"
                rows.append(dict(zip(header, cells)))
                i += 1
            found.append((header, rows))
        else:
            i += 1
    return found


def sections(text):
    """``{title: body}`` of the ``## `` sections (the title without backticks)."""
    parts = re.split(r"^## ", text, flags=re.M)[1:]
    return {p.splitlines()[0].strip().strip("`"): p for p in parts}


def _code(cell):
    """The text inside the first backticks of ``cell`` (the cell itself without any)."""
    m = re.search(r"`([^`]*)`", cell)
    return m.group(1) if m else cell


def doc_tables(text):
    """``(endpoints, parameters)``: ``{node: {key: row}}`` for every node section."""
    endpoints, parameters = {}, {}
    for title, body in sections(text).items():
        for header, rows in tables(body):
            if header[:2] == ["name", "kind"]:
                table = endpoints.setdefault(title, {})
                for r in rows:
                    key = (r["kind"], _code(r["name"]))
                    assert key not in table, f"{title}: {key} listed twice"
                    table[key] = r
            elif header[:3] == ["name", "type", "default"]:
                table = parameters.setdefault(title, {})
                for r in rows:
                    name = _code(r["name"])
                    assert name not in table, f"{title}: parameter {name} listed twice"
                    table[name] = r
    return endpoints, parameters


def doc_launch_arguments(text):
    """``{file name: [argument names]}`` of the tables under ``## Launch files``."""
    body = sections(text).get("Launch files", "")
    out, current = {}, None
    for line in body.splitlines():
        m = re.search(r"`launch/([\w.]+\.launch\.py)`", line)
        if m and not line.lstrip().startswith("|"):
            current = m.group(1)
        elif line.lstrip().startswith("|") and current is not None:
            cells = _cells(line)
            if cells[0].startswith("`"):
                out.setdefault(current, []).append(_code(cells[0]))
    return out


def _read_doc():
    with open(DOC, encoding="utf-8") as fh:
        return fh.read()


# --------------------------------------------------------------------------- checks

def endpoint_problems(code, doc):
    """Differences between the code's endpoints and the page's (list of strings)."""
    problems = []
    for node, endpoints in code.items():
        rows = doc.get(node)
        if rows is None:
            problems.append(f"node {node}: no endpoint table in a '## `{node}`' section")
            continue
        for (kind, name), (type_, qos) in endpoints.items():
            row = rows.get((kind, name))
            if row is None:
                problems.append(f"{node}: {kind} {name} ({type_}) is missing")
                continue
            if kind == "timer":
                if f"`{qos}`" not in row["what it does"]:
                    problems.append(f"{node}: timer {name} must name its rate parameter {qos}")
                continue
            if _code(row["type"]) != type_:
                problems.append(f"{node}: {kind} {name} has type {type_}, the page says "
                                f"{row['type']}")
            want = qos if qos else "services default"
            got = _code(row["qos"]) if qos else row["qos"]
            if got != want:
                problems.append(f"{node}: {kind} {name} has QoS {want}, the page says "
                                f"{row['qos']}")
            direction = "in" if kind in ("subscription", "service") else "out"
            if row["direction"] != direction:
                problems.append(f"{node}: {kind} {name} is direction {direction}, the page "
                                f"says {row['direction']}")
        for key in rows.keys() - endpoints.keys():
            problems.append(f"{node}: the page lists {key[0]} {key[1]}, which the code does "
                            f"not have")
    for node in doc.keys() - code.keys():
        problems.append(f"the page has an endpoint table for {node}, which is not a node")
    return problems


def _range_of(cell):
    m = re.fullmatch(r"\[\s*(-?[\d.e+-]+)\s*,\s*(-?[\d.e+-]+)\s*\]", cell.strip())
    return None if m is None else (float(m.group(1)), float(m.group(2)))


def parameter_problems(code, doc):
    """Differences between the code's parameters and the page's (list of strings)."""
    problems = []
    for node, specs in code.items():
        rows = doc.get(node)
        if rows is None:
            problems.append(f"node {node}: no parameter table in a '## `{node}`' section")
            continue
        for name, spec in specs.items():
            row = rows.get(name)
            if row is None:
                problems.append(f"{node}: parameter {name} is missing")
                continue
            default = spec["default"]
            if row["type"] != ros_type(default):
                problems.append(f"{node}: {name} is a {ros_type(default)}, the page says "
                                f"{row['type']}")
            try:
                documented = json.loads(_code(row["default"]))
            except ValueError:
                documented = row["default"]
            if documented != default or ros_type(documented) != ros_type(default):
                problems.append(f"{node}: {name} defaults to {json.dumps(default)}, the page "
                                f"says {row['default']}")
            bounded = spec["low"] is not None or spec["high"] is not None
            want = (float(spec["low"]), float(spec["high"])) if bounded else None
            if _range_of(row["range"]) != want:
                problems.append(f"{node}: {name} has range {want}, the page says "
                                f"{row['range'] or 'none'}")
            run_time = "no" if spec["read_only"] else "yes"
            if row["run time"] != run_time:
                problems.append(f"{node}: {name} run time is {run_time}, the page says "
                                f"{row['run time']}")
        for name in rows.keys() - specs.keys():
            problems.append(f"{node}: the page lists parameter {name}, which the code does "
                            f"not declare")
    for node in doc.keys() - code.keys():
        problems.append(f"the page has a parameter table for {node}, which is not a node")
    return problems


def launch_problems(code, doc):
    problems = []
    for name, arguments in code.items():
        documented = doc.get(name, [])
        for argument in set(arguments) - set(documented):
            problems.append(f"{name}: launch argument {argument} is missing")
        for argument in set(documented) - set(arguments):
            problems.append(f"{name}: the page lists launch argument {argument}, which the "
                            f"file does not declare")
    return problems


def test_every_endpoint_and_timer_is_documented_with_its_type_and_qos():
    problems = endpoint_problems(code_endpoints(), doc_tables(_read_doc())[0])
    assert not problems, "docs/ros-interfaces.md is out of date:\n" + "\n".join(problems)


def test_every_parameter_is_documented_with_its_type_default_range_and_run_time():
    problems = parameter_problems(code_parameters(), doc_tables(_read_doc())[1])
    assert not problems, "docs/ros-interfaces.md is out of date:\n" + "\n".join(problems)


def test_every_launch_argument_is_documented():
    problems = launch_problems(code_launch_arguments(), doc_launch_arguments(_read_doc()))
    assert not problems, "docs/ros-interfaces.md is out of date:\n" + "\n".join(problems)


def test_the_code_tables_are_read_in_full():
    """The reader sees every node and a plausible number of rows (guards the parser)."""
    endpoints, parameters = code_endpoints(), code_parameters()
    nodes = {"trajectory_server", "demo_collector", "sim_bridge", "bottle_detector",
             "arm_executor"}
    assert set(endpoints) == set(parameters) == nodes
    assert endpoints["trajectory_server"][("service", "plan")] == ("nav_msgs/srv/GetPlan", "")
    assert ("timer", "camera") in endpoints["sim_bridge"]
    assert parameters["demo_collector"]["random_seed"]["high"] == 2 ** 31 - 1
    assert len(parameters["bottle_detector"]["camera_pose"]["default"]) == 16
    assert not parameters["trajectory_server"]["negative_weight"]["read_only"]
    assert sum(map(len, endpoints.values())) >= 20
    assert set(code_launch_arguments()) == {"pndmp.launch.py", "sim.launch.py"}


def _without_line(text, needle):
    lines = text.splitlines(keepends=True)
    hits = [i for i, line in enumerate(lines) if needle in line]
    assert len(hits) == 1, needle
    return "".join(lines[:hits[0]] + lines[hits[0] + 1:])


@pytest.mark.parametrize("row, message", [
    ("| `rollout_contacts` | subscription", "demo_collector: subscription rollout_contacts"),
    ("| `plan` | service", "trajectory_server: service plan"),
    ("| `camera` | timer", "sim_bridge: timer camera"),
])
def test_a_missing_endpoint_row_fails(row, message):
    text = _without_line(_read_doc(), row)
    problems = endpoint_problems(code_endpoints(), doc_tables(text)[0])
    assert any(p.startswith(message) and "missing" in p for p in problems), problems


def test_a_missing_parameter_row_fails():
    text = _without_line(_read_doc(), "| `target_margin` |")
    problems = parameter_problems(code_parameters(), doc_tables(text)[1])
    assert problems == ["demo_collector: parameter target_margin is missing"]


def test_a_wrong_type_qos_default_or_range_fails():
    text = _read_doc()
    text = text.replace("| `model` | subscription | `std_msgs/msg/String` | `MODEL` |",
                        "| `model` | subscription | `std_msgs/msg/String` | `PATH` |")
    text = text.replace("| `max_skew` | double | `0.02` | [0.0, 10.0] |",
                        "| `max_skew` | double | `0.05` | [0.0, 1.0] |")
    endpoint = endpoint_problems(code_endpoints(), doc_tables(text)[0])
    parameter = parameter_problems(code_parameters(), doc_tables(text)[1])
    assert endpoint == ["trajectory_server: subscription model has QoS MODEL, the page says "
                        "`PATH`"]
    assert len(parameter) == 2 and all(p.startswith("bottle_detector: max_skew")
                                       for p in parameter)


def test_a_row_the_code_does_not_have_fails():
    text = _read_doc().replace(
        "| `model_path` | string | `\"~/.ros/pndmp/model.json\"` |",
        "| `old_parameter` | string | `\"\"` | | no | gone |\n"
        "| `model_path` | string | `\"~/.ros/pndmp/model.json\"` |")
    problems = parameter_problems(code_parameters(), doc_tables(text)[1])
    assert problems == ["trajectory_server: the page lists parameter old_parameter, which the "
                        "code does not declare"]


def test_a_missing_launch_argument_fails():
    text = _read_doc()
    lines = text.splitlines(keepends=True)
    at = [i for i, line in enumerate(lines) if line.startswith("| `rviz` |")]
    assert len(at) == 1
    text = "".join(lines[:at[0]] + lines[at[0] + 1:])
    problems = launch_problems(code_launch_arguments(), doc_launch_arguments(text))
    assert problems == ["sim.launch.py: launch argument rviz is missing"]
