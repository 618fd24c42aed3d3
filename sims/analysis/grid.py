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
    def combination(self) -> str:
        """The identity of its varied values, hashable where a value is a list (a varied
        ``drawbar_programme_n``): the points of one combination share it."""
        return repr(self.values)

    @property
    def file_name(self) -> str:
        """The point's result file name under ``points/``."""
        return hashlib.sha1(self.key.encode()).hexdigest()[:16] + ".json"

    @property
    def record(self) -> dict[str, Any]:
        """The point as stored in its result file (JSON-ready)."""
        return {"speed_kmh": self.speed_kmh, "values": [list(kv) for kv in self.values]}

    @classmethod
    def from_record(cls, record: Any) -> Point | None:
        """The point of a stored :attr:`record`; None if the record is not one."""
        try:
            values = tuple((str(k), v) for k, v in record["values"])
            return cls(float(record["speed_kmh"]), values)
        except (KeyError, TypeError, ValueError):
            return None


def value_text(value: Any) -> str:
    """A varied value as a scenario file writes it: ``true``, ``0.8``, ``5000``, ``plough``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.12g}"  # 5000.0 -> 5000, 0.1234567 and 0.1234568 told apart
    return str(value)


def combination_label(values: dict[str, Any], short: bool = False, empty: str = "all") -> str:
    """A combination's varied values as ``key=value, ...`` (:func:`value_text`; ``short``: each
    key's last part, ``pressure_bar`` for ``tyres.rear.pressure_bar``), ``empty`` without any."""
    return (
        ", ".join(
            f"{key.split('.')[-1] if short else key}={value_text(value)}"
            for key, value in values.items()
        )
        or empty
    )


def grid(speeds: Sequence[float], varies: Sequence[tuple[str, list[Any]]]) -> list[Point]:
    """All points: the product of the varied values (outer) and the speeds (inner)."""
    keys = [k for k, _ in varies]
    combos = itertools.product(*(values for _, values in varies)) if varies else [()]
    return [
        Point(float(v), tuple(zip(keys, combo, strict=True))) for combo in combos for v in speeds
    ]


def merge_points(grid_points: Sequence[Point], extra: Sequence[Point]) -> list[Point]:
    """``grid_points`` joined by the ``extra`` points not among them (finished points of an
    earlier sweep): the combinations in order of first appearance, each in speed order.
    Without extra points the grid comes back unchanged (in its own order)."""
    known = {p.key for p in grid_points}
    extra = [p for p in extra if p.key not in known]
    if not extra:
        return list(grid_points)
    combos: dict[str, list[Point]] = {}
    for point in [*grid_points, *extra]:
        combos.setdefault(point.combination, []).append(point)
    return [p for pts in combos.values() for p in sorted(pts, key=lambda p: p.speed_kmh)]


@dataclass
class SweepResult:
    """What a sweep produced: its points and their result dicts (by point key)."""

    points: list[Point]
    results: dict[str, dict[str, Any]]
    varied: list[str]


def combinations(result: SweepResult) -> list[tuple[dict[str, Any], list[Point]]]:
    """The varied-value combinations, each with its points in speed order."""
    combos: dict[str, list[Point]] = {}
    for point in result.points:
        combos.setdefault(point.combination, []).append(point)
    return [
        (dict(pts[0].values), sorted(pts, key=lambda p: p.speed_kmh)) for pts in combos.values()
    ]
