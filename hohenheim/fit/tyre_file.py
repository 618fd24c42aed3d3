"""The fitted tyre file: the start file's text with the fitted values written in.

Only the value (and comment) of each fitted or fixed key changes; every other line, comment and
key stays as in the start file, so keys this module does not know pass through. Each fitted
value is commented with its 95 % interval and the files it came from. The result is checked by
loading it back with the same validation as :func:`hohenheim.params.load_tyre`.

A fitted key the start file tabulates over wheel load and inflation pressure (a
``[group.key]`` sub-table) keeps the start file's trends: its table is scaled so that its value
at the fit's reference conditions (the measurements' mean wheel load and the nominal pressure)
is the fitted value, and written as a new sub-table at the end of the file (the old one is
dropped). Fitting the trends themselves needs measurements at several loads and pressures.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path

from hohenheim.fit.solve import FitResult
from hohenheim.operating import ParameterTable
from hohenheim.params import SCHEMA, ParameterError, TyreParams, params_from_dict

_TABLE = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\-]+)\s*\]\s*(#.*)?$")
_KEY = re.compile(r"^(\s*)([A-Za-z0-9_\-]+)(\s*=\s*)([^#]*?)(\s*)(#.*)?$")
_NUMBER = re.compile(r"^[+-]?(\d[\d_]*)(\.\d[\d_]*)?([eE][+-]?\d+)?$")
SHIPPED_PREFIX = "hohenheim/tyres/"


def start_text(tyre: TyreParams) -> str | None:
    """The text of the file ``tyre`` was loaded from (shipped or a path), or None."""
    source = tyre.source
    if source.startswith(SHIPPED_PREFIX):
        resource = resources.files("hohenheim") / "tyres" / source[len(SHIPPED_PREFIX) :]
        if resource.is_file():
            return resource.read_text()
    path = Path(source)
    if path.is_file():
        return path.read_text()
    return None


def render(tyre: TyreParams) -> str:
    """A complete tyre file for ``tyre`` written from scratch (no start file to edit)."""
    lines = [f'name = "{tyre.name}"', ""]
    for group, keys in SCHEMA.items():
        lines.append(f"[{group}]")
        for key in keys:
            lines.append(f"{key} = {number(float(getattr(getattr(tyre, group), key)))}")
        lines.append("")
    for curve_name, abscissa in (("longitudinal_curve", "slip"), ("lateral_curve", "slip_angle")):
        curve = getattr(tyre.tyre_ground, curve_name)
        if curve is not None:
            lines.append(f"[tyre_ground.{curve_name}]")
            lines.append(f"{abscissa} = [{', '.join(number(x) for x in curve.xs)}]")
            lines.append(f"force_ratio = [{', '.join(number(y) for y in curve.ratios)}]")
            lines.append("")
    return "\n".join(lines)


def number(value: float) -> str:
    """A TOML float literal for ``value`` with 10 significant digits."""
    text = f"{value:.10g}"
    return text if any(c in text for c in ".e") else text + ".0"


def table_text(table: ParameterTable, comment: str) -> list[str]:
    """A parameter table as TOML lines (``[group.key]``, its axes and values)."""
    lines = [f"[{table.name}]  # {comment}"]
    if table.load:
        lines.append(f"load_n = [{', '.join(number(v) for v in table.load)}]")
    if table.pressure:
        lines.append(f"pressure_pa = [{', '.join(number(v) for v in table.pressure)}]")
    rows = [f"[{', '.join(number(v) for v in row)}]" for row in table.values]
    if table.load and table.pressure:
        lines += ["values = [", *(f"  {row}," for row in rows), "]"]
    elif table.load:
        lines.append(f"values = {rows[0]}")
    else:
        lines.append(f"values = [{', '.join(number(row[0]) for row in table.values)}]")
    return lines


def edit(
    text: str,
    values: Mapping[str, float],
    comments: Mapping[str, str],
    name: str,
    tables: Mapping[str, ParameterTable] | None = None,
) -> str:
    """``text`` with each ``group.key`` of ``values`` set (and its comment replaced by
    ``comments[key]``) and the top-level ``name`` set to ``name``. A key of ``tables`` (given
    in ``text`` as a ``[group.key]`` sub-table) gets that table instead, appended at the end."""
    tables = tables or {}
    table = ""
    done: set[str] = set()
    named = False
    out = []
    for line in text.splitlines():
        header = _TABLE.match(line)
        if header:
            table = header.group(1)
            if table not in tables:
                out.append(line)
            continue
        if table in tables:  # the old table's lines are dropped
            continue
        match = _KEY.match(line)
        if match and table == "" and match.group(2) == "name":
            named = True
            out.append(f'{match.group(1)}name = "{name}"')
            continue
        full = f"{table}.{match.group(2)}" if match else ""
        if match and full in values:
            if not _NUMBER.match(match.group(4).strip()):
                raise ParameterError(
                    f"cannot write the fitted {full}: its value in the start file is not a plain "
                    f"number ({match.group(4).strip()!r})"
                )
            indent, key, equals = match.group(1), match.group(2), match.group(3)
            out.append(f"{indent}{key}{equals}{number(values[full])}  # {comments[full]}")
            done.add(full)
            continue
        out.append(line)
    for full, new in tables.items():
        out += ["", *table_text(new, comments[full])]
        done.add(full)
    missing = [k for k in values if k not in done]
    if missing:
        raise ParameterError(
            f"cannot write the fitted value(s) {', '.join(missing)}: not found as 'key = number' "
            "in their table of the start file"
        )
    if not named:
        out.insert(0, f'name = "{name}"')
    return "\n".join(out) + "\n"


def scaled_table(table: ParameterTable, value: float, load: float, pressure: float):
    """``table`` scaled so that its value at ``load`` (N), ``pressure`` (Pa) is ``value``."""
    factor = value / table.at(load, pressure)
    rows = tuple(tuple(v * factor for v in row) for row in table.values)
    return dataclasses.replace(table, values=rows), factor


def fitted_text(
    result: FitResult, sources: Sequence[str], reference_load: float | None = None
) -> str:
    """The fitted tyre file's text for ``result`` (fitted from the files ``sources``, whose
    mean wheel load is ``reference_load``, N; default the start file's operating point)."""
    start = result.start_tyre
    values: dict[str, float] = {e.name: e.value for e in result.estimates}
    files = ", ".join(sources)
    comments = {}
    for e in result.estimates:
        interval = (
            f"[{e.low:.4g}, {e.high:.4g}] {e.unit}"
            if math.isfinite(e.std_error)
            else "not determined by the data"
        )
        bound = "; ON A BOUND of its range" if e.on_bound else ""
        comments[e.name] = f"FITTED: 95 % interval {interval}, from {files}{bound}"
    for name, value in result.fixed.items():
        values[name] = value
        comments[name] = "FIXED at this value in the fit"
    name = f"{start.name}-fitted"
    text = start_text(start)
    if text is not None:
        # Values the start tyre holds that differ from its file (set in code) are written too.
        on_file = params_from_dict(tomllib.loads(text), start.source)
        for group, keys in SCHEMA.items():
            for key in keys:
                full = f"{group}.{key}"
                mine = getattr(getattr(start, group), key)
                if (
                    full not in values
                    and isinstance(mine, int | float)
                    and mine != getattr(getattr(on_file, group), key)
                ):
                    values[full] = float(mine)
                    comments[full] = "the fit's start value (differs from the start file)"
    tables = {}
    on_start = params_from_dict(tomllib.loads(text), start.source) if text is not None else None
    load, pressure = _reference(start if on_start is None else on_start, reference_load)
    for full in list(values):
        original = on_start.table(full) if on_start is not None else None
        if original is None:
            continue
        tables[full], factor = scaled_table(original, values[full], load, pressure)
        comments[full] += (
            f"; the start file's table scaled by {factor:.6g} to the fitted value at "
            f"{load:g} N, {pressure:g} Pa (its trends over load and pressure ASSUMED as there)"
        )
    header = [
        f"# Fitted by tractor-sim fit from {files} (loss {result.loss}),",
        f"# starting from {start.source}. Values not marked FITTED or FIXED are the start file's.",
    ]
    body = edit(text if text is not None else render(start), values, comments, name, tables)
    return "\n".join(header) + "\n" + body


def _reference(tyre: TyreParams, load: float | None) -> tuple[float, float]:
    """The conditions (N, Pa) a fitted constant belongs to."""
    point = tyre.operating_point
    default_load = point.load if point is not None else 0.0
    return (default_load if load is None else load), tyre._pressure(None)


def write_fitted(
    result: FitResult,
    path: str | Path,
    sources: Sequence[str],
    reference_load: float | None = None,
) -> Path:
    """Write the fitted tyre file to ``path`` and check it loads back with the fitted values
    (a tabulated one at ``reference_load``, N, see :func:`fitted_text`)."""
    path = Path(path)
    text = fitted_text(result, sources, reference_load)
    loaded = params_from_dict(tomllib.loads(text), str(path))
    load, pressure = _reference(loaded, reference_load)
    for e in result.estimates:
        back = loaded.value(e.name, load, pressure)
        if not math.isclose(back, e.value, rel_tol=1e-9, abs_tol=1e-300):
            raise ParameterError(f"{path}: {e.name} reads back as {back!r}, not {e.value!r}")
    path.write_text(text)
    return path
