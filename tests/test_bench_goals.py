"""``make bench`` prints every goal beside its measured ratio; ``make bench-check`` fails on a
miss. The sections are replaced by stand-ins here (the real ones time the machine)."""

from __future__ import annotations

import sys
import types

import pytest

from bench import run as bench_run
from bench.goals import Goal, print_goals


def test_a_goal_is_met_on_its_side_of_the_limit() -> None:
    assert Goal("a / b", 1.5, 1.5).met
    assert not Goal("a / b", 1.5001, 1.5).met
    assert Goal("seconds kept", 29.5, 29.0, at_least=True).met
    assert not Goal("seconds kept", 28.9, 29.0, at_least=True).met
    assert Goal("a / b", 1.2, 1.3).line() == "goal a / b = 1.200 (goal <= 1.3): met"
    assert Goal("a / b", 1.4, 1.3).line() == "MISSED: a / b = 1.400 (goal <= 1.3)"


def test_print_goals_returns_the_missed(capsys: pytest.CaptureFixture[str]) -> None:
    missed = print_goals([Goal("x", 1.0, 2.0), Goal("y", 3.0, 2.0)])
    assert [g.name for g in missed] == ["y"]
    assert capsys.readouterr().out.splitlines() == [
        "goal x = 1.000 (goal <= 2): met",
        "MISSED: y = 3.000 (goal <= 2)",
    ]


@pytest.mark.parametrize("measured", [1.1, 1.9])
def test_check_exits_non_zero_only_on_a_miss(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], measured: float
) -> None:
    section = types.ModuleType("bench_stand_in")
    section.TITLE = "stand-in"
    section.run = lambda: [Goal("stand-in ratio", measured, 1.5)]
    monkeypatch.setitem(sys.modules, "bench_stand_in", section)
    monkeypatch.setattr(bench_run, "SECTIONS", ["bench_stand_in"])
    missed = measured > 1.5
    assert bench_run.main(["--check"]) == (1 if missed else 0)
    assert bench_run.main([]) == 0  # make bench reports, never fails
    out = capsys.readouterr().out
    assert ("MISSED: stand-in ratio = 1.900 (goal <= 1.5)" in out) == missed
    assert ("goal stand-in ratio = 1.100 (goal <= 1.5): met" in out) != missed


@pytest.mark.parametrize(("argv", "said"), [(["--help"], "SECTION"), (["nosuch"], "nosuch")])
def test_help_and_unknown_sections_run_nothing(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], argv: list, said: str
) -> None:
    """``--help`` prints the usage and an unknown section is an error (exit 2), neither runs a
    section nor says "all 0 goals met"."""
    monkeypatch.setattr(bench_run, "SECTIONS", ["bench_never_imported"])
    with pytest.raises(SystemExit) as done:
        bench_run.main(argv)
    assert done.value.code == (0 if argv == ["--help"] else 2)
    printed = capsys.readouterr()
    assert said in printed.out + printed.err
    assert "goals met" not in printed.out


def test_ratios_are_medians_of_paired_batches_not_of_the_best() -> None:
    """One lucky batch of the yardstick (0.5 s among 1 s) would move the ratio of the best
    batches from 2 to 4; the median of the rounds' ratios stays at 2."""
    from bench.tractor_bench import Times

    times = Times({"a": 2.0, "b": 0.5})
    times.samples = {"a": [2.0, 2.0, 2.0], "b": [1.0, 0.5, 1.0]}
    assert times.ratio("a", "b") == 2.0
    assert times["a"] / times["b"] == 4.0
    times.samples = {"a": [2.0, 3.0], "b": [1.0, 1.0]}
    assert times.ratio("a", "b") == 2.5  # an even count: the mean of the middle two
