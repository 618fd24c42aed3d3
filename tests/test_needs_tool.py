"""The ``needs_tool`` marker: a missing program skips naming its Debian package, locally; with
``TRACTOR_SIM_REQUIRE_ALL=1`` (CI) the same test fails, so nothing stays untested there."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest_plugins = ["pytester"]

CONFTEST = Path(__file__).with_name("conftest.py").read_text()
TESTS = """
import pytest

@pytest.mark.needs_tool("no-such-program-tractor-sim", package="no-such-package")
def test_missing():
    raise AssertionError("must not run")

@pytest.mark.needs_tool("sh", package="dash")
def test_present():
    pass
"""


def test_a_missing_tool_skips_naming_its_package(
    pytester: pytest.Pytester, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("TRACTOR_SIM_REQUIRE_ALL", raising=False)
    pytester.makeconftest(CONFTEST)
    pytester.makepyfile(TESTS)
    result = pytester.runpytest("-rs")
    result.assert_outcomes(passed=1, skipped=1)
    result.stdout.fnmatch_lines(["*no-such-program-tractor-sim*no-such-package*"])


def test_on_ci_a_missing_tool_fails(
    pytester: pytest.Pytester, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("TRACTOR_SIM_REQUIRE_ALL", "1")
    pytester.makeconftest(CONFTEST)
    pytester.makepyfile(TESTS)
    result = pytester.runpytest()
    result.assert_outcomes(passed=1, errors=1)
    result.stdout.fnmatch_lines(["*apt-get install no-such-package*"])
