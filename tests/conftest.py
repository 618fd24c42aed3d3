"""Test-wide settings.

- On CI (``CI=true``) hypothesis draws the same examples every run, so a green or red result is
  reproducible; locally it explores new examples each run.
- What a test needs from the machine, beyond Python packages: ``@pytest.mark.needs_tool(
  "xvfb-run", package="xvfb")`` (an external program) and ``@pytest.mark.needs_gl`` (headless
  OpenGL, EGL or OSMesa). Where it is missing the test skips with a reason naming the Debian
  package(s) to install, so ``make test`` passes on a bare machine. With
  ``TRACTOR_SIM_REQUIRE_ALL=1`` (set by ``.ci/run``, which installs those packages) such a skip
  is a failure instead, so CI keeps every test running. To add a kind of requirement, add its
  marker and its check to :data:`REQUIREMENTS`.
"""

from __future__ import annotations

import functools
import os
import shutil
from collections.abc import Callable

import pytest
from hypothesis import settings

#: Environment variable that turns a missing tool into a failure (set by ``.ci/run``).
REQUIRE_ALL = "TRACTOR_SIM_REQUIRE_ALL"

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
    settings.load_profile("ci")


def _truthy(name: str) -> bool:
    return os.environ.get(name, "").strip().lower() in ("1", "true", "yes")


def _missing_tool(program: str, package: str | None = None) -> str | None:
    """None if ``program`` is on PATH, else why the test cannot run."""
    if shutil.which(program) is not None:
        return None
    package = package or program
    return (
        f"needs `{program}`, which is not on PATH: install the Debian package `{package}` "
        f"(apt-get install {package}; .ci/run does)"
    )


@functools.cache
def _missing_gl() -> str | None:
    """None if headless OpenGL renders (probed once per session), else why not (the message
    names the Debian packages)."""
    from sims.errors import UserError
    from sims.viz.gl import gl_backend

    try:
        gl_backend()
    except UserError as err:
        return f"needs headless OpenGL: {err}"
    return None


#: Marker name -> (description for ``--markers``, check: marker args -> None or the reason).
REQUIREMENTS: dict[str, tuple[str, Callable[..., str | None]]] = {
    "needs_tool": (
        "needs_tool(program, package): runs `program`, from the Debian package `package`",
        _missing_tool,
    ),
    "needs_gl": ("needs_gl: renders with headless OpenGL (EGL or OSMesa)", _missing_gl),
}


def pytest_configure(config: pytest.Config) -> None:
    for description, _ in REQUIREMENTS.values():
        config.addinivalue_line(
            "markers", f"{description}; skipped where missing, a failure with {REQUIRE_ALL}=1"
        )


def pytest_runtest_setup(item: pytest.Item) -> None:
    """Skip (or, with ``TRACTOR_SIM_REQUIRE_ALL=1``, fail) tests whose requirements are
    missing from the machine."""
    for name, (_, check) in REQUIREMENTS.items():
        for marker in item.iter_markers(name=name):
            reason = check(*marker.args, **marker.kwargs)
            if reason is None:
                continue
            if _truthy(REQUIRE_ALL):
                pytest.fail(f"{reason} [{REQUIRE_ALL} is set, so a missing tool is a failure]")
            pytest.skip(reason)
