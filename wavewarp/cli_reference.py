"""The command-line reference page, written from the argument parser itself, so the docs list
exactly the commands and flags that `wavewarp --help` knows (docs/conf.py writes docs/cli.md
from it at every build).

  python -m wavewarp.cli_reference [OUT.md]
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

HEADER = """# Command-line reference

Written from `wavewarp`'s argument parser at every docs build: each command with its usage, its
arguments and its options, as `wavewarp COMMAND --help` prints them. Exit status: 0 when at
least one trial reached a target, 3 when none did, 2 for bad input, 4 when a run cannot go on,
130 when interrupted (143 on SIGTERM).
"""


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _helps(parser: argparse.ArgumentParser) -> dict[str, str]:
    """Each sub-command's one-line help, as the parent's listing shows it."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return {a.dest: a.help or "" for a in action._choices_actions}
    return {}


def _escape(text: str) -> str:
    """Table-cell text: no pipes, no line breaks, and no angle brackets MyST would read as HTML."""
    return text.replace("|", "\\|").replace("\n", " ").replace("<", "&lt;").replace(">", "&gt;")


def _option_rows(parser: argparse.ArgumentParser) -> list[str]:
    rows = []
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        if action.help == argparse.SUPPRESS:
            continue
        if action.option_strings:
            name = ", ".join(action.option_strings)
            if action.nargs != 0:
                metavar = action.metavar or (action.dest.upper() if not action.choices else
                                             "{" + ",".join(map(str, action.choices)) + "}")
                name += f" {metavar}"
            name = f"`{name}`"
        else:
            name = f"`{action.metavar or action.dest}`"
        rows.append(f"| {name} | {_escape(action.help or '')} |")
    return rows


def _section(parser: argparse.ArgumentParser, path: list[str], help_text: str, level: int) -> list[str]:
    title = " ".join(path)
    lines = [f"{'#' * level} `{title}`", ""]
    if help_text:
        sentence = help_text[0].upper() + help_text[1:] + ("" if help_text.endswith(".") else ".")
        lines += [_escape(sentence), ""]
    usage = parser.format_usage().strip()
    if usage.startswith("usage: "):
        usage = usage[len("usage: "):]
    lines += ["```text", usage, "```", ""]
    rows = _option_rows(parser)
    if rows:
        lines += ["| argument | meaning |", "|---|---|", *rows, ""]
    page = re.search(r"docs/([\w.-]+\.md)", parser.epilog or "")
    if page:  # the page `--help` ends by naming, linked (a page that does not exist fails the build)
        lines += [f"More: [](<{page.group(1)}>).", ""]
    helps = _helps(parser)
    for name, sub in _subcommands(parser).items():
        lines += _section(sub, path + [name], helps.get(name, ""), min(level + 1, 4))
    return lines


def render(parser: argparse.ArgumentParser) -> str:
    """The Markdown page for `parser` (the `wavewarp` parser or a copy of it)."""
    lines = [HEADER]
    helps = _helps(parser)
    for name, sub in _subcommands(parser).items():
        lines += _section(sub, [parser.prog, name], helps.get(name, ""), 2)
    return "\n".join(lines).rstrip() + "\n"


def write(path: Path) -> bool:
    """Write the page for the real parser to `path` if it changed; True when it did."""
    from .cli import build_parser

    text = render(build_parser())
    if path.exists() and path.read_text() == text:
        return False
    part = path.with_name(f".{path.name}.{os.getpid()}")  # whole or not at all, for a build beside another
    part.write_text(text)
    os.replace(part, path)
    return True


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/cli.md")
    write(target)
    print(target)
