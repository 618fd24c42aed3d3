"""The grid of a sweep: its points (speed times the ``--vary`` values) and their results."""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Point:
    """One sweep point: the speed (km/h) and the varied scenario values."""

    speed_kmh: float
    values: tuple[tuple[str, Any], ...] = ()

    @property
    def overrides(self) -> dict[str, Any]:
        """Scenario overrides of this point (file units)."""
        return {"speed_kmh": self.speed_kmh, **dict(self.values)}

    @property
    def key(self) -> str:
        """A stable, readable identity of the point."""
        parts = [f"speed_kmh={self.speed_kmh:g}"] + [f"{k}={v!r}" for k, v in self.values]
        return ",".join(parts)

    @property
    def file_name(self) -> str:
        """The point's result file name under ``points/``."""
        return hashlib.sha1(self.key.encode()).hexdigest()[:16] + ".json"


def grid(speeds: Sequence[float], varies: Sequence[tuple[str, list[Any]]]) -> list[Point]:
    """All points: the product of the varied values (outer) and the speeds (inner)."""
    keys = [k for k, _ in varies]
    combos = itertools.product(*(values for _, values in varies)) if varies else [()]
    return [
        Point(float(v), tuple(zip(keys, combo, strict=True))) for combo in combos for v in speeds
    ]


@dataclass
class SweepResult:
    """What a sweep produced: its points and their result dicts (by point key)."""

    points: list[Point]
    results: dict[str, dict[str, Any]]
    varied: list[str]


def combinations(result: SweepResult) -> list[tuple[dict[str, Any], list[Point]]]:
    """The varied-value combinations, each with its points in speed order."""
    combos: dict[tuple, list[Point]] = {}
    for point in result.points:
        combos.setdefault(point.values, []).append(point)
    return [
        (dict(values), sorted(pts, key=lambda p: p.speed_kmh)) for values, pts in combos.items()
    ]
