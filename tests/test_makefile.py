"""``make demo`` / ``make test`` install the project only when ``pyproject.toml`` changed."""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.needs_tool("make", package="make")
@pytest.mark.parametrize("target", ["install", "install-test"])
def test_install_runs_only_when_pyproject_changed(tmp_path: Path, target: str) -> None:
    shutil.copy(ROOT / "Makefile", tmp_path)
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    (tmp_path / ".venv" / "bin").mkdir(parents=True)
    (tmp_path / ".venv" / "bin" / "python").write_text("")  # the venv exists

    def planned() -> str:  # what make would run (-n: print, do not run)
        done = subprocess.run(
            ["make", "-n", target], cwd=tmp_path, capture_output=True, text=True, timeout=60
        )
        assert done.returncode == 0, done.stderr
        return done.stdout

    assert "pip install" in planned()  # never installed
    stamp = tmp_path / ".venv" / (".installed" if target == "install" else ".installed-test")
    stamp.write_text("")
    assert "pip" not in planned()  # installed, pyproject.toml unchanged: nothing to do
    later = time.time() + 10
    os.utime(tmp_path / "pyproject.toml", (later, later))
    assert "pip install" in planned()  # pyproject.toml changed: install again
