"""``pndmp --help`` and every command's help: usage lines kept, no reST markup."""
import argparse
import importlib
import re

import pytest

from pndmp_cli import COMMANDS, build_parser, plain_text

MARKUP = re.compile(r"``|:[a-z]+:`|`[^`\s][^`]*`")


def _parsers(parser, prefix=("pndmp",)):
    """Every parser under ``parser`` (itself, its commands, their actions): (argv, parser)."""
    yield prefix, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, prefix + (name,))


def _all_help():
    return [(" ".join(argv), p.format_help()) for argv, p in _parsers(build_parser())]


def test_every_command_and_action_has_a_parser():
    names = {argv for argv, _ in _all_help()}
    assert {"pndmp"} | {f"pndmp {c}" for c, _, _ in COMMANDS} <= names
    assert {"pndmp store list", "pndmp store export", "pndmp store import"} <= names


@pytest.mark.parametrize("argv, text", _all_help())
def test_help_shows_no_rest_markup(argv, text):
    assert not MARKUP.search(text), f"{argv}: {MARKUP.search(text).group()!r} in\n{text}"


@pytest.mark.parametrize("name, module_name", [(c, m) for c, m, _ in COMMANDS])
def test_command_help_keeps_the_docstring_usage_lines(name, module_name):
    """The indented lines of a command's docstring (its usage block) appear as written."""
    doc = importlib.import_module(module_name).__doc__
    text = dict(_all_help())[f"pndmp {name}"]
    usage = [line for line in plain_text(doc).splitlines() if line.startswith(" ")]
    for line in usage:
        assert line in text.splitlines(), f"{line!r} lost from pndmp {name} --help"
    if name in ("demo", "store", "learn"):
        assert usage, f"pndmp {name}: its docstring has a usage block"


def test_help_exits_zero_and_starts_with_usage(capsys):
    from pndmp_cli import main

    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: pndmp ")
    assert "Run 'pndmp COMMAND --help' for a command's options." in out


@pytest.mark.parametrize("text, expected", [
    ("The ``pndmp`` command: :func:`~pndmp_core.dagger.dagger` and `x`.",
     "The pndmp command: pndmp_core.dagger.dagger and x."),
    ("one\ntwo ``a``\n\n    keep   this  line\n    and ``this``\n\nthree",
     "one two a\n\n    keep   this  line\n    and this\n\nthree"),
])
def test_plain_text_drops_markup_refills_paragraphs_keeps_indented_blocks(text, expected):
    assert plain_text(text) == expected


def test_plain_text_refills_to_the_width():
    words = " ".join(["word"] * 60)
    lines = plain_text(words, width=40).splitlines()
    assert max(len(line) for line in lines) <= 40 and " ".join(lines) == words
