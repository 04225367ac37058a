"""MkDocs hook: one reference page per subcommand, made from the command line's own parser.

The pages are generated at build time from ``skylight_addon.cli.build_parser()`` (which imports no
bpy), so the reference never drifts from the options the command takes.
"""

import argparse
import sys
from pathlib import Path

from mkdocs.structure.files import File

REPO_ROOT = Path(__file__).resolve().parents[2]


def _subcommands():
    """(name, parser) of every subcommand, in the order ``--help`` lists them."""
    if str(REPO_ROOT) not in sys.path:
        sys.path.insert(0, str(REPO_ROOT))
    from skylight_addon.cli import build_parser

    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return list(action.choices.items())


def _option_rows(parser):
    """Markdown table rows of a parser's arguments: the spellings and the help text."""
    rows = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        names = ", ".join(f"`{s}`" for s in action.option_strings) or f"`{action.dest.upper()}`"
        if action.metavar and action.option_strings:
            names += f" `{action.metavar}`"
        text = (action.help or "").replace("|", "\\|").replace("\n", " ")
        if "%(default)" in text:
            text = text % {"default": action.default}
        rows.append(f"| {names} | {text} |")
    return rows


def _page(name, parser):
    usage = parser.format_usage().strip()
    lines = [f"# skylight {name}", "", parser.description or "", "", "```", usage, "```", "",
             "| argument | meaning |", "| --- | --- |", *_option_rows(parser), ""]
    return "\n".join(lines)


def _index(commands):
    lines = ["# The command line", "",
             "`python scripts/skylight.py SUBCOMMAND ...` (the bpy module) or "
             "`blender -b [file.blend] -P scripts/skylight.py -- SUBCOMMAND ...`. Every command prints "
             "one JSON line on stdout (its result); notes and Blender's messages go to stderr. An error "
             "you can cause is one line on stderr and exit status 2.", "",
             "| command | what it does |", "| --- | --- |"]
    for name, parser in commands:
        first = (parser.description or "").split(". ")[0].replace("\n", " ").strip().rstrip(".")
        lines.append(f"| [`{name}`]({name}.md) | {first} |")
    return "\n".join(lines + [""])


def on_config(config):
    """List every subcommand's page under the nav's "Command line" entry."""
    pages = ["cli/index.md"] + [f"cli/{name}.md" for name, _ in _subcommands()]
    for i, item in enumerate(config["nav"]):
        if isinstance(item, dict) and item.get("Command line") == "cli/index.md":
            config["nav"][i] = {"Command line": pages}
    return config


def on_files(files, config):
    """Add ``cli/index.md`` and ``cli/NAME.md`` for every subcommand to the site's files."""
    commands = _subcommands()
    files.append(File.generated(config, "cli/index.md", content=_index(commands)))
    for name, parser in commands:
        files.append(File.generated(config, f"cli/{name}.md", content=_page(name, parser)))
    return files
