"""Every command named in docs/decisions.md (and its pages docs/decisions/*.md) and README.md
exists and accepts its arguments.

Convention (also stated at the top of docs/decisions.md): a command is a line inside a fenced
code block (```` ``` ```` or ```` ```sh ````) that starts with ``pndmp ``, ``python -m ``,
``python bench/`` or ``make ``; a trailing backslash continues it on the next line. Commands
are checked in-process, without running them:

- ``pndmp ...``: the ``pndmp`` parser accepts the arguments, and the command's ``--help``
  exits 0;
- ``python -m MODULE ...`` and ``python bench/SCRIPT.py ...``: the module (or script) has a
  ``build_parser()`` whose parser accepts the arguments, and its ``--help`` exits 0;
  ``python -m pytest FILE::TEST`` names a test function that exists;
- ``make TARGET``: the Makefile has the target.

Each section of docs/decisions.md that reports numbers (every ``## `` section but the
introduction, the dropped numbers and the helpers' notes) names at least one command.
"""
import argparse
import contextlib
import glob
import importlib
import importlib.util
import io
import os
import re
import shlex
import sys

import pytest

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
DOCS = ("docs/decisions.md", "README.md") + tuple(
    sorted(os.path.relpath(p, ROOT).replace(os.sep, "/")
           for p in glob.glob(os.path.join(ROOT, "docs", "decisions", "*.md"))))
PREFIXES = ("pndmp ", "python -m ", "python bench/", "make ")
FENCE = re.compile(r"^```[A-Za-z]*\n(.*?)^```", re.M | re.S)
NO_COMMAND_SECTIONS = ("Dropped numbers", "How to read this page", "Notes from the helpers")


def _read(name):
    with open(os.path.join(ROOT, name), encoding="utf-8") as fh:
        return fh.read()


def commands_in(text):
    """The commands of ``text`` (see the module docstring), continuation lines joined."""
    found = []
    for block in FENCE.findall(text):
        joined = re.sub(r"\s*\\\n\s*", " ", block)
        for line in joined.splitlines():
            line = line.strip()
            if line.startswith(PREFIXES):
                found.append(line.split(" #")[0].strip())
    return found


def _all_commands():
    return [(doc, cmd) for doc in DOCS for cmd in commands_in(_read(doc))]


def _exit_code(parser, argv):
    """Parse ``argv`` with ``parser``; return the exit code (None when it did not exit)."""
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            parser.parse_args(argv)
        except SystemExit as exc:
            return exc.code
    return None


def _command_chain(parser, argv):
    """The leading sub-command names of ``argv`` (``["store", "list"]`` and so on)."""
    chain = []
    while True:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        rest = argv[len(chain):]
        if not subs or not rest or rest[0] not in subs[0].choices:
            return chain
        parser = subs[0].choices[rest[0]]
        chain.append(rest[0])


def _load_script(path):
    spec = importlib.util.spec_from_file_location(
        "_docs_" + os.path.splitext(os.path.basename(path))[0], os.path.join(ROOT, path))
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module      # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def _check_parser(parser, argv, cmd):
    assert _exit_code(parser, argv) is None, f"{cmd!r}: its arguments do not parse"
    assert _exit_code(parser, ["--help"]) == 0, f"{cmd!r}: --help does not exit 0"


def check_command(cmd):
    """Raise AssertionError unless ``cmd`` exists and parses (see the module docstring)."""
    words = shlex.split(cmd)
    if words[0] == "pndmp":
        from pndmp_cli import build_parser

        parser, argv = build_parser(), words[1:]
        assert _exit_code(parser, argv) is None, f"{cmd!r}: its arguments do not parse"
        assert _exit_code(parser, _command_chain(parser, argv) + ["--help"]) == 0, cmd
    elif words[0] == "make":
        targets = set(re.findall(r"^([A-Za-z][\w-]*):", _read("Makefile"), re.M))
        assert words[1] in targets, f"{cmd!r}: no such Makefile target"
    elif words[:2] == ["python", "-m"] and words[2] == "pytest":
        for node in words[3:]:
            path, _, name = node.partition("::")
            assert f"\ndef {name}(" in _read(path), f"{cmd!r}: no test {name} in {path}"
    elif words[:2] == ["python", "-m"]:
        module = importlib.import_module(words[2])
        assert hasattr(module, "build_parser"), f"{cmd!r}: {words[2]} has no build_parser()"
        _check_parser(module.build_parser(), words[3:], cmd)
    else:
        assert words[1].startswith("bench/") and os.path.exists(os.path.join(ROOT, words[1]))
        module = _load_script(words[1])
        assert hasattr(module, "build_parser"), f"{cmd!r}: {words[1]} has no build_parser()"
        _check_parser(module.build_parser(), words[2:], cmd)


@pytest.mark.parametrize("doc, cmd", _all_commands())
def test_command_exists_and_parses_its_arguments(doc, cmd):
    check_command(cmd)


def test_both_pages_name_commands():
    counts = {doc: len(commands_in(_read(doc))) for doc in DOCS}
    assert all(n > 0 for n in counts.values()), counts


def test_every_section_with_numbers_names_a_command():
    text = _read("docs/decisions.md")
    sections = re.split(r"^## ", text, flags=re.M)[1:]
    for section in sections:
        title = section.splitlines()[0]
        if title.startswith(NO_COMMAND_SECTIONS):
            continue
        assert commands_in(section), f"docs/decisions.md section {title!r} names no command"


@pytest.mark.parametrize("cmd, message", [
    ("pndmp demo nowhere", "do not parse"),
    ("pndmp experiment letters --no-such-option", "do not parse"),
    ("python -m pndmp_experiments.research.pnem_research --part c", "do not parse"),
    ("python bench/core.py --threads many", "do not parse"),
    ("make nothing", "no such Makefile target"),
    ("python -m pytest test/test_docs_commands.py::test_that_is_not_there", "no test"),
])
def test_a_wrong_command_fails_the_check(cmd, message):
    with pytest.raises(AssertionError, match=message):
        check_command(cmd)


def test_commands_in_joins_continuations_and_ignores_prose_and_other_tools():
    text = ("pndmp demo grasp (prose, not a command)\n"
            "```sh\npndmp demo obstacle \\\n    --max-iter 8   # comment\n"
            "ros2 launch pndmp sim.launch.py\n```\n"
            "```\nmake test\n```\n")
    assert commands_in(text) == ["pndmp demo obstacle --max-iter 8", "make test"]
