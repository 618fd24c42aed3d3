"""Help text for the command line: plain text from docstrings, and defaults shown once.

Module docstrings are written in reST for the developers' documentation; :func:`plain` turns
them into what a terminal should show (``code`` -> code, :data:`x.y` -> x.y, ...).
:class:`Formatter` keeps the description's paragraphs and appends "(default: ...)" to an
option's help unless the help already says its default or there is none to say.
"""

from __future__ import annotations

import argparse
import re
import textwrap

#: reST roles (``:data:`x```, ``:class:`~a.b```) -> the bare name.
_ROLE = re.compile(r":[a-z]+:`~?([^`<]+?)(?:\s*<[^>]*>)?`")
#: Inline literals, emphasis and interpreted text: ````x````, ``*x*``, ```x```.
_LITERAL = re.compile(r"``(.+?)``")
_INTERPRETED = re.compile(r"(?<![`\w])`([^`]+)`(?![`\w])")
_EMPHASIS = re.compile(r"(?<![*\w])\*\*?([^*\s][^*]*?)\*\*?(?![*\w])")


def plain(text: str | None) -> str:
    """``text`` (reST) as plain text for a terminal: roles, literals and emphasis unwrapped."""
    if not text:
        return ""
    text = _ROLE.sub(
        lambda m: m.group(1).rsplit(".", 1)[-1] if "~" in m.group(0) else m.group(1), text
    )
    text = _LITERAL.sub(r"\1", text)
    text = _INTERPRETED.sub(r"\1", text)
    return _EMPHASIS.sub(r"\1", text).strip()


def command_description(doc: str | None) -> str:
    """A command's description from its module docstring, as plain text. The first line
    ("``tractor-sim run SCENARIO``: drive ...") restates the usage, which argparse prints
    anyway: only what follows its colon is kept."""
    lines = plain(doc).splitlines()
    if not lines:
        return ""
    first = lines[0].split(": ", 1)[-1].strip()
    first = first[:1].upper() + first[1:]
    return "\n".join([first, *lines[1:]]).strip()


class Formatter(argparse.HelpFormatter):
    """Descriptions re-flowed to the terminal paragraph by paragraph (blank lines and "- "
    list items kept); "(default: X)" after an option's help when it has a default worth
    stating and the help does not already mention it."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        blocks: list[str] = []
        for paragraph in text.split("\n\n"):
            items: list[str] = []
            for line in paragraph.splitlines():
                if line.lstrip().startswith("- ") or not items:
                    items.append(line.strip())
                else:
                    items[-1] += " " + line.strip()
            for item in items:
                hanging = indent + ("  " if item.startswith("- ") else "")
                blocks.append(
                    textwrap.fill(item, width, initial_indent=indent, subsequent_indent=hanging)
                )
            blocks.append("")
        return "\n".join(blocks).rstrip()

    def _get_help_string(self, action: argparse.Action) -> str | None:
        help_ = action.help or ""
        default = action.default
        if (
            "default" in help_
            or "%(default)" in help_
            or default is None
            or default is False
            or default == []
            or default is argparse.SUPPRESS
            or action.option_strings == []  # positionals say it in their help
        ):
            return help_
        return f"{help_} (default: %(default)s)"
