"""The parameter vector of a fit: which tyre parameters, their bounds and their scaling.

Names on the command line are the tyre file's ``group.key`` (``stiffness.lateral_c1``), a key
alone where it is unique (``lateral_c1``), the paper's symbol (``c1y``), or a group name
(``stiffness``, ``damping``, ``tyre_ground``, ``geometry``: the members of that group the given
files depend on). With no names, the default is chosen from the measured columns: for every
excited horizontal force the spring ``c1, c2``, the damping ``d`` and the curve's peak and shape
of that direction; for a vertical test ``c_z, d_z``, and the runout ``e_ro, phi_ro`` when the
file has the rotation angle ``phi``.

A parameter fitted as a table (:mod:`hohenheim.fit.tables`) enters as one scaled parameter per
node, after the constants, each starting from the start tyre's value at that node; the tyre of
a parameter vector holds the fitted tables in place of the start's.

Bounds are the ranges of :data:`hohenheim.params.SCHEMA`. The optimiser works on scaled
values: ``ln(value)`` where the range spans two decades or more and the start is positive (a
zero lower bound is floored at :data:`LOG_FLOOR` times the upper one), else
``value / scale`` with ``scale = max(|start|, 1 % of the range)``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from hohenheim.fit.measurement import Measurement
from hohenheim.fit.tables import TableSpec
from hohenheim.params import SCHEMA, OperatingPoint, ParameterError, TyreParams

#: Paper symbol -> tyre file name of every parameter the kernel's forces depend on.
SYMBOLS: dict[str, str] = {
    "c1x": "stiffness.longitudinal_c1",
    "c2x": "stiffness.longitudinal_c2",
    "d_x": "damping.longitudinal",
    "mu_x": "tyre_ground.longitudinal_peak",
    "k_x": "tyre_ground.longitudinal_shape",
    "c1y": "stiffness.lateral_c1",
    "c2y": "stiffness.lateral_c2",
    "d_y": "damping.lateral",
    "mu_y": "tyre_ground.lateral_peak",
    "k_y": "tyre_ground.lateral_shape",
    "c_z": "stiffness.vertical",
    "d_z": "damping.vertical",
    "e_ro": "geometry.runout_amplitude",
    "phi_ro": "geometry.runout_phase",
    "r0": "geometry.unloaded_radius",
    "r_dyn": "geometry.rolling_radius",
}
SYMBOL_OF: dict[str, str] = {name: symbol for symbol, name in SYMBOLS.items()}
#: Parameters of the tyre file that no measured force depends on.
NOT_FITTABLE: dict[str, str] = {
    "geometry.width": "the kernel does not use the width",
    "tyre_ground.rolling_resistance": "the rig measures no rolling-resistance moment",
}
#: Groups a name on the command line may stand for.
GROUPS = ("stiffness", "damping", "tyre_ground", "geometry")
#: Parameters of each force direction (the default for an excited horizontal channel).
DIRECTION = {
    "F_x": ("c1x", "c2x", "d_x", "mu_x", "k_x"),
    "F_y": ("c1y", "c2y", "d_y", "mu_y", "k_y"),
}
#: A channel counts as excited when its range exceeds this fraction of the file's largest.
EXCITED_FRACTION = 0.01
#: A zero lower bound of a log-scaled parameter is floored at this fraction of the upper one.
LOG_FLOOR = 1e-9
#: Log scaling where the range spans at least this ratio (two decades).
LOG_RATIO = 100.0


def _all_names() -> list[str]:
    return [f"{g}.{k}" for g in SCHEMA for k in SCHEMA[g]]


def resolve_name(name: str, source: str = "--params") -> str:
    """The tyre file name ``group.key`` of a command-line name (dotted, bare key, symbol)."""
    name = name.strip()
    if name in SYMBOLS:
        return SYMBOLS[name]
    everything = _all_names()
    if name in everything:
        return name
    matches = [full for full in everything if full.split(".", 1)[1] == name]
    if len(matches) == 1:
        return matches[0]
    if len(matches) > 1:
        raise ParameterError(
            f"{source}: parameter name '{name}' is ambiguous ({', '.join(matches)}); "
            "give it with its group"
        )
    # Only --params takes a group (select expands it); --fix and --start name one parameter.
    groups = f"the groups {', '.join(GROUPS)}, " if source == "--params" else ""
    raise ParameterError(
        f"{source}: unknown parameter '{name}'; allowed: {groups}"
        f"the symbols {', '.join(SYMBOLS)}, or group.key names ({', '.join(everything)})"
    )


def excited_channels(measurement: Measurement) -> list[str]:
    """Measured channels whose range is a noticeable part of the file's largest range."""
    ranges = {c: float(np.ptp(v)) for c, v in measurement.channels.items()}
    largest = max(ranges.values(), default=0.0)
    return [c for c, r in ranges.items() if largest > 0 and r > EXCITED_FRACTION * largest]


def relevant(measurements: Sequence[Measurement]) -> list[str]:
    """The parameters (``group.key``) the given files determine, in the order of SYMBOLS:
    the default set plus the unloaded radius for files with a hub height."""
    symbols: set[str] = set()
    for m in measurements:
        if m.kind == "horizontal":
            for channel in excited_channels(m):
                symbols.update(DIRECTION[channel])
        else:
            symbols.update(("c_z", "d_z"))
            if m.phi is not None:
                symbols.update(("e_ro", "phi_ro"))
            if m.hub_height is not None:
                symbols.add("r0")
    return [SYMBOLS[s] for s in SYMBOLS if s in symbols]


def default_names(measurements: Sequence[Measurement]) -> list[str]:
    """The default parameter set chosen from the measured columns (see the module)."""
    return [n for n in relevant(measurements) if n != SYMBOLS["r0"]]


def _check_fittable(name: str, tyre: TyreParams, source: str) -> None:
    if name in NOT_FITTABLE:
        raise ParameterError(f"{source}: {name} cannot be fitted: {NOT_FITTABLE[name]}")
    tg = tyre.tyre_ground
    if name.startswith("tyre_ground.longitudinal") and tg.longitudinal_curve is not None:
        raise ParameterError(
            f"{source}: {name} cannot be fitted: {tyre.source} gives a tabulated longitudinal "
            "curve, which replaces the exponential one"
        )
    if name.startswith("tyre_ground.lateral") and tg.lateral_curve is not None:
        raise ParameterError(
            f"{source}: {name} cannot be fitted: {tyre.source} gives a tabulated lateral "
            "curve, which replaces the exponential one"
        )


def select(
    requested: Iterable[str] | None,
    fixed: Iterable[str],
    measurements: Sequence[Measurement],
    tyre: TyreParams,
    tabulated: Iterable[str] = (),
) -> list[str]:
    """The fitted constant parameters (``group.key``): the requested names (or the default)
    with the groups expanded and the fixed ones and those fitted as tables (``tabulated``)
    removed. A name both requested and fixed (or tabulated), or nothing left to fit, is a
    :class:`ParameterError`."""
    fixed_names = {resolve_name(n, "--fix") for n in fixed}
    tables = set(tabulated)
    for name in tables & fixed_names:
        raise ParameterError(f"--table and --fix: {name} cannot be fixed and fitted at once")
    left_out = fixed_names | tables
    chosen: list[str] = []
    requested = list(requested or [])
    if not requested:
        chosen = [n for n in default_names(measurements) if n not in left_out]
    for name in requested:
        name = name.strip()
        if name in GROUPS:
            members = [n for n in relevant(measurements) if n.startswith(name + ".")]
            chosen += [n for n in members if n not in left_out and n not in chosen]
            continue
        full = resolve_name(name)
        if full in fixed_names:
            raise ParameterError(
                f"--params {name} and --fix: {full} cannot be fixed and fitted at once"
            )
        if full in tables:
            raise ParameterError(
                f"--params {name} and --table: {full} is fitted either as one constant or as "
                "a table, not both"
            )
        if full not in chosen:
            chosen.append(full)
    for name in tables:
        _check_fittable(name, tyre, "--table")
    for name in chosen:
        _check_fittable(name, tyre, "--params")
    if SYMBOLS["r0"] in chosen and SYMBOLS["r_dyn"] in chosen:
        raise ParameterError(
            "--params: r0 and r_dyn cannot be fitted together (r_dyn must not exceed r0); "
            "fit one with the other fixed"
        )
    if not chosen and not tables:
        raise ParameterError(
            "--params: no parameter left to fit (the measured columns excite none of the "
            "requested ones, or all are fixed)"
        )
    return chosen


def value_of(tyre: TyreParams, name: str) -> float:
    """The value of parameter ``group.key`` in ``tyre``."""
    group, key = name.split(".", 1)
    return float(getattr(getattr(tyre, group), key))


def unit_of(name: str) -> str:
    """The unit of parameter ``group.key`` (from SCHEMA)."""
    group, key = name.split(".", 1)
    return SCHEMA[group][key].unit


@dataclass(frozen=True)
class Scaled:
    """One fitted parameter: its bounds (SI) and the map to the optimiser's scaled value."""

    name: str  # group.key
    start: float
    low: float
    high: float
    log: bool
    scale: float  # linear scaling: value = x*scale
    table: TableSpec | None = None  # a node of this table (None: a constant parameter)
    node: tuple[int, int] = (0, 0)  # (pressure row, load column) of the node

    @property
    def symbol(self) -> str:
        """The paper's symbol, or the key where it has none."""
        return SYMBOL_OF.get(self.name, self.name.split(".", 1)[1])

    @property
    def load(self) -> float | None:
        """The node's load (N); None for a constant or a table without a load axis."""
        return self.table.node_load(self.node[1]) if self.table else None

    @property
    def pressure(self) -> float | None:
        """The node's pressure (Pa); None for a constant or a table without a pressure axis."""
        return self.table.node_pressure(self.node[0]) if self.table else None

    @property
    def where(self) -> str:
        """``" at 20 kN, 1.6 bar"`` for a table node, empty for a constant (for messages)."""
        return f" at {self.table.node_label(*self.node)}" if self.table else ""

    def to_x(self, value: float) -> float:
        """Scaled value of ``value`` (SI)."""
        return math.log(value) if self.log else value / self.scale

    def from_x(self, x: float) -> float:
        """SI value of the scaled ``x``, kept within the bounds (rounding); the start's scaled
        value gives the start exactly."""
        if x == self.to_x(self.start):
            return self.start
        value = math.exp(x) if self.log else x * self.scale
        return min(max(value, self.low), self.high)

    def slope(self, value: float) -> float:
        """d value / d x at ``value``."""
        return value if self.log else self.scale


def _scaled(
    name: str, start: float, low: float, high: float, table: TableSpec | None = None, node=(0, 0)
) -> Scaled:
    floor = max(low, LOG_FLOOR * high)
    log = start > 0.0 and high / floor >= LOG_RATIO
    if log:
        low = floor
        start = max(start, low)
    scale = max(abs(start), 0.01 * (high - low))
    return Scaled(name, start, low, high, log, scale, table, node)


def _bounds(name: str, tyre: TyreParams) -> tuple[float, float]:
    group, key = name.split(".", 1)
    spec = SCHEMA[group][key]
    low, high = spec.low, spec.high
    g = tyre.geometry
    # The rolling radius must not exceed the unloaded radius (checked by TyreParams).
    if name == SYMBOLS["r_dyn"]:
        high = min(high, g.unloaded_radius)
    if name == SYMBOLS["r0"]:
        low = max(low, g.rolling_radius)
    return low, high


@dataclass(frozen=True)
class ParameterSpace:
    """The fitted parameters in order (constants, then the tables' nodes), and the tyre every
    other value comes from."""

    base: TyreParams
    parameters: tuple[Scaled, ...]
    tables: tuple[TableSpec, ...] = ()
    point: OperatingPoint | None = None  # the fitted tyre's operating point (with tables)

    @classmethod
    def build(
        cls,
        base: TyreParams,
        names: Sequence[str],
        tables: Sequence[TableSpec] = (),
        point: OperatingPoint | None = None,
    ) -> ParameterSpace:
        """Bounds and scaling for ``names`` (``group.key``) and the nodes of ``tables``,
        starting from ``base`` (a node starts at ``base``'s value there)."""
        parameters = []
        for name in names:
            low, high = _bounds(name, base)
            parameters.append(_scaled(name, value_of(base, name), low, high))
        for spec in tables:
            low, high = _bounds(spec.name, base)
            for i, j in spec.nodes():
                load, pressure = spec.node_load(j), spec.node_pressure(i)
                at_load = load if load is not None else (point.load if point else 0.0)
                if pressure is None and point is not None:
                    pressure = point.pressure
                start = base.value(spec.name, at_load, pressure)
                parameters.append(_scaled(spec.name, start, low, high, spec, (i, j)))
        return cls(base, tuple(parameters), tuple(tables), point)

    @property
    def names(self) -> list[str]:
        """The fitted parameters' names, ``group.key``."""
        return [p.name for p in self.parameters]

    @property
    def size(self) -> int:
        """Number of fitted parameters."""
        return len(self.parameters)

    def x_start(self) -> np.ndarray:
        """Scaled start vector."""
        return np.array([p.to_x(p.start) for p in self.parameters])

    def x_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Scaled lower and upper bounds."""
        return (
            np.array([p.to_x(p.low) for p in self.parameters]),
            np.array([p.to_x(p.high) for p in self.parameters]),
        )

    def values(self, x: np.ndarray) -> np.ndarray:
        """SI values of the scaled vector ``x``."""
        return np.array([p.from_x(float(v)) for p, v in zip(self.parameters, x, strict=True)])

    def slopes(self, values: np.ndarray) -> np.ndarray:
        """d value / d x of each parameter at ``values`` (SI)."""
        return np.array([p.slope(float(v)) for p, v in zip(self.parameters, values, strict=True)])

    def tyre(self, values: np.ndarray) -> TyreParams:
        """The base tyre with the fitted parameters set to ``values`` (SI): the constants
        replaced, the fitted tables in place of any the base has for those parameters."""
        pairs = list(zip(self.parameters, values, strict=True))
        constants = {p.name: float(v) for p, v in pairs if p.table is None}
        tyre = self.base.with_values(**constants) if constants else self.base
        if not self.tables:
            return tyre
        point = self.point or tyre.operating_point
        assert point is not None
        made = []
        for spec in self.tables:
            made.append(spec.table([float(v) for p, v in pairs if p.table is spec]))
        replaced = {spec.name for spec in self.tables}
        kept = tuple(t for t in tyre.tables if t.name not in replaced)
        updated: dict[str, dict[str, float]] = {}
        for table in made:
            updated.setdefault(table.group, {})[table.key] = table.at(point.load, point.pressure)
        groups = {g: dataclasses.replace(getattr(tyre, g), **kv) for g, kv in updated.items()}
        return dataclasses.replace(tyre, tables=kept + tuple(made), operating_point=point, **groups)
