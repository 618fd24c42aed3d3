"""Test-wide settings.

- On CI (``CI=true``) hypothesis draws the same examples every run, so a green or red result is
  reproducible; locally it explores new examples each run.
- ``@pytest.mark.needs_tool("xvfb-run", package="xvfb")``: a test that runs an external program
  skips, with a reason naming the Debian package that provides it, where the program is
  missing (so ``make test`` passes on a bare machine). With ``TRACTOR_SIM_REQUIRE_ALL=1`` (set by
  ``.ci/run``, which installs those packages) such a skip is a failure instead, so CI keeps
  every test running.
"""

from __future__ import annotations

import os
import shutil

import pytest
from hypothesis import settings

#: Environment variable that turns a missing tool into a failure (set by ``.ci/run``).
REQUIRE_ALL = "TRACTOR_SIM_REQUIRE_ALL"

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
    settings.load_profile("ci")


def _truthy(name: str) -> bool:
    return os.environ.get(name, "").strip().lower() in ("1", "true", "yes")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        "needs_tool(program, package): the test runs `program` (from the Debian package "
        f"`package`); skipped where it is missing, a failure with {REQUIRE_ALL}=1",
    )


def pytest_runtest_setup(item: pytest.Item) -> None:
    """Skip (or, with ``TRACTOR_SIM_REQUIRE_ALL=1``, fail) tests whose tools are missing."""
    for marker in item.iter_markers(name="needs_tool"):
        program = marker.args[0] if marker.args else marker.kwargs["program"]
        package = marker.kwargs.get("package", marker.args[1] if len(marker.args) > 1 else program)
        if shutil.which(program) is not None:
            continue
        reason = (
            f"needs `{program}`, which is not on PATH: install the Debian package `{package}` "
            f"(apt-get install {package}; .ci/run does)"
        )
        if _truthy(REQUIRE_ALL):
            pytest.fail(f"{reason} [{REQUIRE_ALL} is set, so a missing tool is a failure]")
        pytest.skip(reason)
