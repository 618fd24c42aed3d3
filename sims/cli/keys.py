"""``tractor-sim keys``: every scenario key that a scenario file and ``--set`` accept.

One line per key with its default, allowed range (or choices), unit and meaning, read from the
schema (:data:`sims.scenario.SCHEMA`), so the list cannot drift from what is checked.
"""

from __future__ import annotations

import argparse
from typing import Any

from sims.cli.help import Formatter, command_description


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``keys`` command."""
    parser = subparsers.add_parser(
        "keys",
        help="list every scenario key (--set KEY=VALUE) with default, range, unit and meaning",
        description=command_description(__doc__),
        formatter_class=Formatter,
    )
    parser.add_argument(
        "section",
        nargs="?",
        default=None,
        help="only this section, e.g. driver or tyres.rear (default: every section)",
    )
    parser.set_defaults(func=run)


def _value(value: Any, section: str = "") -> str:
    if value is None and section.startswith("tyres."):  # the tyre file's nominal pressure
        return "(tyre file's)"
    if value is None and section.startswith("terrain.soil"):  # the preset's value unless set
        return "(preset's)"
    if value is None:  # tractor.<part> keys: the tractor file's value unless set
        return "(tractor's)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def key_rows(section: str | None = None) -> list[tuple[str, str, str, str, str]]:
    """(key, default, range, unit, meaning) of every key (of ``section``), in schema order."""
    from sims.errors import UserError
    from sims.scenario import SCHEMA, key_unit

    if section is not None and section not in SCHEMA:
        raise UserError(
            f"keys {section}: unknown section; the sections: "
            + ", ".join(s for s in SCHEMA if s)
            + " (and '' for the top level)"
        )
    rows = []
    for name, keys in SCHEMA.items():
        if section is not None and name != section:
            continue
        for key, spec in keys.items():
            if spec.choices is not None:
                allowed = " | ".join(spec.choices)
            elif spec.low is not None and spec.kind is int:
                allowed = f"{int(spec.low)} to {int(spec.high)}"
            elif spec.low is not None:
                allowed = f"{spec.low:g} to {spec.high:g}"
            elif spec.kind is bool:
                allowed = "true | false"
            else:
                allowed = "text" if spec.kind is str else "list"
            dotted = f"{name}.{key}" if name else key
            default = _value(spec.default, name)
            rows.append((dotted, default, allowed, key_unit(key, spec), spec.meaning))
    return rows


#: Widest line of the key table (characters): a key's meaning wraps below its line.
TABLE_WIDTH = 100
_INDENT = "    "


def format_keys(rows: list[tuple[str, str, str, str, str]]) -> str:
    """The rows as a table at most :data:`TABLE_WIDTH` wide: per key one aligned line (key,
    default, allowed range with its unit), its meaning indented on the line(s) below."""
    import textwrap

    header = ("KEY", "DEFAULT", "ALLOWED (UNIT)")
    lines = [(k, d, f"{a} {u}".strip()) for k, d, a, u, _ in rows]
    widths = [max(len(r[i]) for r in [header, *lines]) for i in range(2)]

    def line(cells: tuple[str, str, str]) -> str:
        return f"{cells[0].ljust(widths[0])}  {cells[1].ljust(widths[1])}  {cells[2]}".rstrip()

    out = [line(header), f"{_INDENT}MEANING"]
    for cells, row in zip(lines, rows, strict=True):
        out.append(line(cells))
        out += textwrap.wrap(row[4], TABLE_WIDTH, initial_indent=_INDENT, subsequent_indent=_INDENT)
    return "\n".join(out)


FOOTER = (
    "\nSet any of them in a scenario file ([section] tables) or with --set KEY=VALUE\n"
    "(VALUE in TOML syntax; a bare word is text)."
)


def run(args: argparse.Namespace) -> int:
    """Print the keys."""
    print(format_keys(key_rows(args.section)))
    print(FOOTER)
    return 0


class ListKeysAction(argparse.Action):
    """``--list-keys`` on the commands that take a scenario: print the keys and exit (like
    ``--help``, before the other arguments are checked)."""

    def __init__(self, option_strings: list[str], dest: str, **kwargs: Any):
        kwargs.setdefault("help", "list every scenario key that --set accepts, and exit")
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *_: Any) -> None:
        print(format_keys(key_rows()))
        print(FOOTER)
        parser.exit()
