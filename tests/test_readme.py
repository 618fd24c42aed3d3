"""Every command in the README runs as written, from a fresh clone.

The shell commands of the README's ```sh / ```bash blocks are extracted and run in order
(through ``sims.cli.main``, the ``tractor-sim`` entry point) in a scratch folder holding a copy
of ``examples/``. Where an option allows, a command is made cheap by a shorter simulated time
(appended options: the last one wins); the rest of the command is exactly the README's. Only
the commands listed in :data:`NOT_RUN` are skipped, each with its reason.
"""

from __future__ import annotations

import re
import shlex
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

#: Commands not run here: (predicate on argv, reason).
NOT_RUN: list[tuple[Callable[[list[str]], bool], str]] = [
    (lambda a: a[:2] == ["make", "test"], "make test runs this very suite"),
    (
        lambda a: a[:2] == ["make", "demo"],
        "make demo takes about a minute, beyond this suite's budget; its parts (rig, run, "
        "sweep, render) run here as the README's tractor-sim commands",
    ),
    (
        lambda a: a[:2] == ["tractor-sim", "view"],
        "the viewer needs a display; tests/sims/test_render.py runs it on Xvfb",
    ),
    (
        lambda a: "--scheduler" in a,
        "needs a Dask scheduler at that address; tests/sims/test_sweep.py runs a local cluster",
    ),
]


def readme_commands(text: str) -> list[str]:
    """The commands of the ```sh/```bash blocks: continuation lines joined, comments and
    blank lines dropped."""
    commands = []
    for block in re.findall(r"^```(?:sh|bash)\n(.*?)^```", text, flags=re.S | re.M):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line, comments=True)
            if words:
                commands.append(shlex.join(words))
    return commands


def _option(argv: list[str], name: str) -> str | None:
    return argv[argv.index(name) + 1] if name in argv else None


def cheap(argv: list[str]) -> list[str]:
    """``argv`` with a short simulated time where the command has an option for it."""
    command = argv[1] if len(argv) > 1 else ""
    if command == "run":
        return [*argv, "--duration-s", "1"]
    if command == "render":
        still_at = _option(argv, "--still-at-s")
        return [*argv, "--duration-s", f"{float(still_at) + 0.2:g}" if still_at else "0.5"]
    if command == "sweep" and "--runup" in argv:
        return [*argv, "--runup-duration-s", "10", "--settle-s", "0.5"]
    if command == "sweep":
        return [*argv, "--settle-s", "0.5", "--window-s", "1.2", "--no-modes"]
    return argv


COMMANDS = readme_commands(README.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def clone(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A scratch folder laid out like a fresh clone for the README's paths: examples/."""
    folder = tmp_path_factory.mktemp("clone")
    shutil.copytree(ROOT / "examples", folder / "examples")
    return folder


def test_the_readme_has_its_commands() -> None:
    programs = {shlex.split(c)[0] for c in COMMANDS}
    assert programs == {"make", "tractor-sim"}
    assert len(COMMANDS) >= 15
    for predicate, reason in NOT_RUN:  # every exception still names a README command
        assert any(predicate(shlex.split(c)) for c in COMMANDS), reason


def _not_run(command: str) -> bool:
    return any(predicate(shlex.split(command)) for predicate, _ in NOT_RUN)


#: The README commands run here: all but those of :data:`NOT_RUN` (which are not collected, so
#: the suite skips nothing; the test above checks that each exception still names a command).
RUN = [(i, c) for i, c in enumerate(COMMANDS) if not _not_run(c)]


def test_only_the_listed_commands_are_left_out() -> None:
    left_out = [c for c in COMMANDS if _not_run(c)]
    assert len(left_out) == len(NOT_RUN), left_out  # one README command per exception


@pytest.mark.parametrize(
    "command",
    [c for _, c in RUN],
    ids=[f"{i:02d}-{' '.join(shlex.split(c)[:3])}" for i, c in RUN],
)
def test_readme_command_runs_as_written(
    command: str, clone: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    argv = shlex.split(command)
    from sims.cli import main

    monkeypatch.chdir(clone)
    code = main(cheap(argv)[1:])
    captured = capsys.readouterr()
    assert code == 0, f"{command}\n{captured.err[-2000:]}"
    assert "Traceback" not in captured.err
    for option in ("--out", "--video", "--still"):  # what the command says it writes
        path = _option(argv, option)
        if path is not None:
            assert (clone / path).exists(), f"{command}: {path} not written"
