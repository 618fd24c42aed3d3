"""The packaging ships every data file it should: each file beside the code (tyres, scenarios,
tractors, MJCF) is matched by a ``package-data`` pattern of its own folder's package, so an
install has it and setuptools has no folder to warn about."""

from __future__ import annotations

import fnmatch
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hohenheim", "sims", "models")


def test_every_data_file_is_package_data() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    setuptools = config["tool"]["setuptools"]
    assert setuptools["packages"]["find"]["namespaces"] is True  # data folders as packages
    package_data: dict[str, list[str]] = setuptools["package-data"]
    unshipped = []
    for top in PACKAGES:
        for path in (ROOT / top).rglob("*"):
            if not path.is_file() or path.suffix in (".py", ".pyc") or "__pycache__" in path.parts:
                continue
            package = ".".join(path.parent.relative_to(ROOT).parts)
            patterns = package_data.get(package, [])
            if not any(fnmatch.fnmatch(path.name, p) for p in patterns):
                unshipped.append(str(path.relative_to(ROOT)))
    assert not unshipped, f"not in [tool.setuptools.package-data]: {unshipped}"
    assert isinstance(config["project"]["license"], str)  # an SPDX expression, not a table
