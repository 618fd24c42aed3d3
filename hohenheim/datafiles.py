"""The project's data-file reader: TOML files by path or shipped in a package, and text files.

One home for reading the data files of every package (tyres here, scenarios in ``sims``): a
name without a path is looked up among the files a package ships (read with
:mod:`importlib.resources`), anything else is read as a path. Text is UTF-8; a byte-order mark
at the start (as spreadsheets write) is dropped. Every problem raises the caller's error type,
naming the file. Imports nothing of the project, so every layer may use it.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any


def shipped_files(package: str, folder: str) -> list[str]:
    """Names (without ``.toml``) of the TOML files shipped in ``package/folder``."""
    root = resources.files(package) / folder
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def decode_text(raw: bytes, source: str, kind: str, error: type[Exception]) -> str:
    """``raw`` as UTF-8 text (a leading byte-order mark dropped); ``error`` if it is not UTF-8."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise error(
            f"{source}: the {kind} file is not UTF-8 text (byte {err.start}: "
            f"{raw[err.start : err.start + 1]!r}); save it as UTF-8"
        ) from None


def read_text(path: str | Path, kind: str, error: type[Exception]) -> str:
    """The UTF-8 text of the file at ``path``; ``error`` naming it if it cannot be read."""
    source = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as err:
        raise error(f"{source}: cannot read {kind} file ({err.strerror})") from None
    return decode_text(raw, source, kind, error)


def read_toml(
    name_or_path: str | Path, package: str, folder: str, kind: str, error: type[Exception]
) -> tuple[dict[str, Any], str]:
    """Parsed TOML and its source name: a file by path, or a file shipped in
    ``package/folder`` by name. Problems raise ``error`` naming the file (``kind`` says what
    it is, e.g. "tyre")."""
    candidate = Path(name_or_path)
    # A path: anything ending in .toml or naming a file (a folder called like a shipped file,
    # e.g. an output folder "runout", does not hide the shipped one).
    if candidate.suffix == ".toml" or candidate.is_file():
        source = str(candidate)
        text = read_text(candidate, kind, error)
    else:
        resource = resources.files(package) / folder / f"{name_or_path}.toml"
        if not resource.is_file():
            raise error(
                f"unknown {kind} '{name_or_path}': not a file, and not one of the shipped "
                f"{kind}s ({', '.join(shipped_files(package, folder))})"
            )
        source = f"{package}/{folder}/{name_or_path}.toml"
        text = decode_text(resource.read_bytes(), source, kind, error)
    try:
        return tomllib.loads(text), source
    except tomllib.TOMLDecodeError as err:
        raise error(f"{source}: not valid TOML ({err})") from None
