"""The ``pndmp`` command line: demos, the paper's experiments, the store, learning from a bag.

One module per command in this package, each with ``add_arguments(parser)`` and
``main(args) -> int``; each calls a plain importable function that returns a results dict.
Expected failures print ``pndmp: error: <what>: <value>`` and exit 1; tracebacks only with
``--verbose``.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import re
import sys
import textwrap

# (command name, module, one-line help). Modules are imported lazily so that a command's
# optional dependencies (pybullet, rosbags, matplotlib) are only needed when it runs.
COMMANDS = (
    ("demo", "pndmp_cli.demo", "run an end-to-end demonstration (letters, grasp, obstacle)"),
    ("experiment", "pndmp_cli.experiment", "reproduce an experiment of the paper"),
    ("store", "pndmp_cli.store", "list, export or import the demonstration store"),
    ("learn", "pndmp_cli.learn", "learn a model file from a rosbag2 of demonstrations"),
    ("data", "pndmp_cli.data", "download a data set into the cache (the 2D letters)"),
)


class CLIError(Exception):
    """An expected failure: printed as one line, exit code 1."""

    def __init__(self, what, value=""):
        super().__init__(f"{what}: {value}" if value != "" else what)


def plain_text(text, width=88):
    """Return a docstring as ``--help`` text: no reST inline markup, paragraphs refilled.

    ``:role:`target``` and ``:role:`~target``` become ``target``, ````literal```` and
    ```text``` become ``literal`` and ``text``. Paragraphs that start unindented are refilled
    to ``width`` columns; indented blocks (usage lines) are kept as written.
    """
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", textwrap.dedent(text).strip())
    text = re.sub(r"``([^`]+)``", r"\1", text)
    text = re.sub(r"`([^`]+)`", r"\1", text)
    blocks = re.split(r"\n\s*\n", text)
    return "\n\n".join(b if b[:1].isspace() else textwrap.fill(" ".join(b.split()), width)
                       for b in blocks)


def build_parser():
    """The ``pndmp`` parser with one subparser per available command.

    Descriptions are the command modules' docstrings as written (usage lines and indentation
    kept, reST markup removed).
    """
    parser = argparse.ArgumentParser(
        prog="pndmp", description=plain_text(__doc__.splitlines()[0]),
        epilog="Run 'pndmp COMMAND --help' for a command's options.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging, tracebacks")
    parser.add_argument("-q", "--quiet", action="store_true", help="warnings and errors only")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module_name, help_text in COMMANDS:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name == module_name:
                continue  # command not built in this version
            raise
        p = sub.add_parser(name, help=help_text, description=plain_text(module.__doc__),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(p)
        p.set_defaults(_module=module, _parser=p)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    level = logging.DEBUG if args.verbose else logging.WARNING if args.quiet else logging.INFO
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args._module.main(args) or 0)
    except CLIError as exc:
        if args.verbose:
            raise
        print(f"pndmp: error: {exc}", file=sys.stderr)
        return 1
    except (ValueError, OSError) as exc:
        if args.verbose:
            raise
        print(f"pndmp: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
