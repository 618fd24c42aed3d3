"""Scenarios: TOML files that say which tractor drives what, where and how long.

Shipped scenarios live in ``sims/scenarios/`` (read with ``importlib.resources``); a user's
file is given by path. Any value can be overridden with ``key=value`` (dotted keys, the value
in TOML syntax, bare words taken as strings), e.g. ``speed_kmh=30``,
``tyres.rear.runout_mm=3`` or ``tyres.rear.pressure_bar=0.8``. Every key is validated against
:data:`SCHEMA`: unknown keys, wrong types and values out of range are errors naming the file,
the key and the allowed range; a pressure must also lie within the tyre file's tables.

Units: the file uses the units in the key names (``_kmh``, ``_mm``, ``_deg``, ``_s``, ``_m``,
``_nm``, ``_kw``, ``_percent``, ``_bar``) because that is how engineers state a manoeuvre;
everything is converted to SI when the simulation is built.
"""

from __future__ import annotations

import copy
import difflib
import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from hohenheim import ParameterError, load_tyre
from hohenheim.datafiles import read_toml, shipped_files
from hohenheim.rig import MAX_SPEED_KMH
from sims import terrain as terrain_mod
from sims.driver import DEFAULT_STEER_RATE_DEG_S, STEER_KINDS, DriverConfig
from sims.errors import UserError
from sims.schema import NUMBER, Key, check_value, key_unit
from sims.simulation import Simulation, TractorSetup
from sims.standard_tyres import FRONT_TYRE, REAR_TYRE
from sims.tractor_config import SCHEMA as TRACTOR_SCHEMA
from sims.tractor_config import TractorConfig, load_tractor

__all__ = ["SCHEMA", "Key", "NUMBER", "Scenario", "key_unit", "load_scenario", "parse_override"]

#: The driver's defaults: the scenario keys default to them (in the keys' units).
_DRIVER = DriverConfig()

#: Section -> key -> spec ("" is the top level).
SCHEMA: dict[str, dict[str, Key]] = {
    "": {
        "name": Key(str, "scenario", meaning="the scenario's name (output folders)"),
        "description": Key(str, "", meaning="one line on what it shows"),
        "duration_s": Key(NUMBER, 20.0, 0.01, 3600.0, meaning="simulated time"),
        "settle_s": Key(NUMBER, 2.0, 0.0, 600.0, meaning="time before the analysis window"),
        "speed_kmh": Key(NUMBER, 0.0, -40.0, MAX_SPEED_KMH, meaning="initial and target speed"),
        "timestep_s": Key(NUMBER, 0.002, 0.0001, 0.01, meaning="physics time step"),
        "footprint_samples": Key(
            int, 9, 1, 64, unit="1", meaning="terrain samples along the footprint"
        ),
        "record_every": Key(int, 1, 1, 1000, unit="1", meaning="record every n-th step"),
        "tractor": Key(str, "standard", meaning="shipped tractor name or TOML path", path=True),
    },
    "tyres.front": {
        "file": Key(str, FRONT_TYRE, meaning="shipped tyre name or TOML path", path=True),
        "runout_mm": Key(NUMBER, 0.0, 0.0, 20.0, meaning="radial runout amplitude"),
        "runout_phase_deg": Key(NUMBER, 0.0, -360.0, 360.0, meaning="left wheel's runout phase"),
        "right_phase_offset_deg": Key(
            NUMBER, 0.0, -360.0, 360.0, meaning="right wheel's phase minus the left's"
        ),
        "pressure_bar": Key(
            NUMBER, None, 0.1, 10.0, meaning="inflation pressure; absent: the file's nominal"
        ),
        "pressure_programme_bar": Key(
            list, [], meaning="[[t_s, bar], ...] after the start (a tyre inflation system)"
        ),
    },
    "tyres.rear": {
        "file": Key(str, REAR_TYRE, meaning="shipped tyre name or TOML path", path=True),
        "runout_mm": Key(NUMBER, 0.0, 0.0, 20.0, meaning="radial runout amplitude"),
        "runout_phase_deg": Key(NUMBER, 0.0, -360.0, 360.0, meaning="left wheel's runout phase"),
        "right_phase_offset_deg": Key(
            NUMBER, 0.0, -360.0, 360.0, meaning="right wheel's phase minus the left's"
        ),
        "pressure_bar": Key(
            NUMBER, None, 0.1, 10.0, meaning="inflation pressure; absent: the file's nominal"
        ),
        "pressure_programme_bar": Key(
            list, [], meaning="[[t_s, bar], ...] after the start (a tyre inflation system)"
        ),
    },
    "driver": {
        "speed_profile_kmh": Key(list, [], meaning="[[t_s, v_kmh], ...] after the start"),
        "four_wheel_drive": Key(
            bool, _DRIVER.four_wheel_drive, meaning="front axle driven through a rigid driveline"
        ),
        "front_lead": Key(
            NUMBER, _DRIVER.front_lead, -0.1, 0.2, meaning="front axle's overspeed (4WD)"
        ),
        "torque_max_nm": Key(
            NUMBER, _DRIVER.torque_max, 0.0, 2e5, meaning="drive torque limit at the wheels"
        ),
        "power_max_kw": Key(
            NUMBER, _DRIVER.power_max / 1e3, 1.0, 1000.0, meaning="drive power limit"
        ),
        "speed_gain": Key(
            NUMBER,
            _DRIVER.speed_gain,
            0.0,
            1e6,
            unit="N m/(m/s)",
            meaning="speed controller, proportional",
        ),
        "speed_integral_gain": Key(
            NUMBER,
            _DRIVER.speed_integral_gain,
            0.0,
            1e6,
            unit="N m/m",
            meaning="speed controller, integral",
        ),
        "steer": Key(str, _DRIVER.steer, choices=tuple(STEER_KINDS), meaning="steering programme"),
        "steer_time_s": Key(
            NUMBER, _DRIVER.steer_time, 0.0, 3600.0, meaning="start of the step, ramp or sine"
        ),
        "steer_angle_deg": Key(
            NUMBER, 0.0, -40.0, 40.0, meaning="step or ramp final angle, sine amplitude"
        ),
        "steer_rate_deg_s": Key(
            NUMBER, DEFAULT_STEER_RATE_DEG_S, 0.0, 1000.0, meaning="ramp steering rate"
        ),
        "steer_frequency_hz": Key(
            NUMBER, _DRIVER.steer_frequency, 0.0, 10.0, meaning="sine frequency"
        ),
        "steer_cycles": Key(
            NUMBER, _DRIVER.steer_cycles, 0.0, 1000.0, unit="1", meaning="sine periods"
        ),
        "lane_offset_m": Key(
            NUMBER, _DRIVER.lane_offset, -20.0, 20.0, meaning="lane change: lateral offset, + left"
        ),
        "lane_length_m": Key(
            NUMBER, _DRIVER.lane_length, 1.0, 1000.0, meaning="lane change: its length"
        ),
        "lane_start_m": Key(
            NUMBER, _DRIVER.lane_start, -1000.0, 10000.0, meaning="lane change: start at this x"
        ),
        "preview_s": Key(
            NUMBER, _DRIVER.preview_time, 0.05, 10.0, meaning="lane change: look-ahead time"
        ),
        "brake_time_s": Key(NUMBER, -1.0, -1.0, 3600.0, meaning="brakes applied at; -1: never"),
        "brake_torque_nm": Key(
            NUMBER, _DRIVER.brake_torque, 0.0, 2e5, meaning="brake torque, sum over all wheels"
        ),
        "brake_ramp_s": Key(
            NUMBER, _DRIVER.brake_ramp, 0.0, 10.0, meaning="time the brake torque ramps in"
        ),
        "brake_front_share": Key(
            NUMBER, _DRIVER.brake_front_share, 0.0, 1.0, meaning="front axle's share of it"
        ),
        "parking_brake": Key(
            bool, _DRIVER.parking_brake, meaning="parking brake on the rear wheels"
        ),
        "parking_torque_nm": Key(
            NUMBER, _DRIVER.parking_torque, 0.0, 2e5, meaning="parking brake, per rear wheel"
        ),
    },
    "terrain": {
        "type": Key(
            str, "flat", choices=("flat", "bump", "iso8608", "profile"), meaning="the ground"
        ),
        "grade_percent": Key(
            NUMBER, 0.0, -100.0, 100.0, meaning="grade, rise over run, + uphill in x"
        ),
        "cross_grade_percent": Key(
            NUMBER, 0.0, -100.0, 100.0, meaning="cross grade, + rising to the left"
        ),
        "friction_scale": Key(NUMBER, 1.0, 0.0, 2.0, meaning="scales both friction peaks"),
        "bump_position_m": Key(NUMBER, 20.0, -1000.0, 10000.0, meaning="bump's leading edge, x"),
        "bump_height_m": Key(NUMBER, 0.05, -1.0, 1.0, meaning="bump height (< 0: a dip)"),
        "bump_length_m": Key(NUMBER, 0.5, 0.01, 100.0, meaning="bump length along x"),
        "bump_shape": Key(str, "cosine", choices=("cosine", "cleat"), meaning="bump profile"),
        "road_class": Key(str, "C", choices=tuple("ABCDEFGH"), meaning="ISO 8608 roughness class"),
        "road_length_m": Key(NUMBER, 400.0, 10.0, 20000.0, meaning="ISO 8608 road length"),
        "road_seed": Key(int, 1, 0, 2**31 - 1, unit="1", meaning="ISO 8608 random seed"),
        "coherence": Key(NUMBER, 0.0, 0.0, 1.0, meaning="ISO 8608 left/right track coherence"),
        "road_dx_m": Key(NUMBER, 0.05, 0.005, 1.0, meaning="ISO 8608 grid spacing"),
        "profile_file": Key(
            str,
            "",
            meaning="profile: CSV distance,left,right in m (relative: to the scenario's folder)",
            path=True,
        ),
    },
}


#: The tractor's parts as sections ``tractor.<part>``: ``--set tractor.implement.mass_kg=1200``
#: (or a ``[tractor.implement]`` table) overrides the tractor file's value; None keeps it.
SCHEMA.update(
    {
        f"tractor.{part}": {key: replace(spec, default=None) for key, spec in keys.items()}
        for part, keys in TRACTOR_SCHEMA.items()
        if part
    }
)


def _check_speed_profile(where: str, value: list[Any]) -> list[list[float]]:
    """``[[t_s, v_kmh], ...]``: times in the range of ``duration_s``, increasing; speeds in the
    range of ``speed_kmh`` (one source of both ranges: :data:`SCHEMA`)."""
    time, speed = SCHEMA[""]["duration_s"], SCHEMA[""]["speed_kmh"]
    previous = 0.0
    points = []
    for i, point in enumerate(value):
        if (
            not isinstance(point, list)
            or len(point) != 2
            or not all(isinstance(p, NUMBER) and not isinstance(p, bool) for p in point)
        ):
            raise UserError(f"{where}[{i}] = {point!r}: must be [t_s, v_kmh], two numbers")
        t, v = float(point[0]), float(point[1])
        if not 0.0 < t <= time.high:
            raise UserError(
                f"{where}[{i}] = {point!r}: time {t:g} s out of range; allowed above 0 to "
                f"{time.high:g} s (the range of duration_s)"
            )
        if t <= previous:
            raise UserError(
                f"{where}[{i}] = {point!r}: times must increase ({t:g} s after {previous:g} s)"
            )
        if not speed.low <= v <= speed.high:
            raise UserError(
                f"{where}[{i}] = {point!r}: speed {v:g} km/h out of range; allowed "
                f"{speed.low:g} to {speed.high:g} km/h (the range of speed_kmh)"
            )
        previous = t
        points.append([t, v])
    return points


#: Keys whose values need more than a type and a range: (section, key) -> checker.
STRUCTURED_CHECKS = {("driver", "speed_profile_kmh"): _check_speed_profile}


def _check(source: str, section: str, key: str, value: Any) -> Any:
    where = f"{source}: {section + '.' if section else ''}{key}"
    value = check_value(SCHEMA[section][key], where, value)
    if (section, key) in STRUCTURED_CHECKS:
        return STRUCTURED_CHECKS[section, key](where, value)
    return value


def _subsections(key: str) -> list[str]:
    """Schema sections below ``key`` (``"tyres"`` -> ``["tyres.front", "tyres.rear"]``)."""
    return [s for s in SCHEMA if s.startswith(f"{key}.")]


def _flatten(data: dict[str, Any], source: str) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {s: {} for s in SCHEMA}
    for key, value in data.items():
        if isinstance(value, dict) and key not in SCHEMA and _subsections(key):
            allowed = ", ".join(f"[{s}]" for s in _subsections(key))
            for sub, table in value.items():
                section = f"{key}.{sub}"
                if not isinstance(table, dict):
                    raise UserError(
                        f"{source}: [{key}] has key {sub!r}, but [{key}] holds only the "
                        f"sections {allowed}"
                    )
                if section not in SCHEMA:
                    raise UserError(f"{source}: unknown section [{section}]; allowed: {allowed}")
                out[section].update(table)
            continue
        if isinstance(value, dict):
            if key not in SCHEMA:
                raise UserError(
                    f"{source}: unknown section [{key}]; allowed: "
                    + ", ".join(f"[{s}]" for s in SCHEMA if s)
                )
            out[key].update(value)
        else:
            out[""][key] = value
    for section, values in out.items():
        unknown = set(values) - set(SCHEMA[section])
        if unknown:
            where = f"[{section}]" if section else "top level"
            raise UserError(
                f"{source}: {where}: unknown key(s) {', '.join(sorted(unknown))}; allowed: "
                + ", ".join(SCHEMA[section])
            )
    return out


def _dotted(section: str, key: str) -> str:
    return f"{section}.{key}" if section else key


def _unknown_key_message(dotted: str) -> str:
    """What ``--set DOTTED=...`` should have said: the keys of the section meant, or the close
    matches among all keys."""
    section, key = _split(dotted)
    if dotted in SCHEMA or _subsections(dotted):  # a section given where a key belongs
        sections = [dotted] if dotted in SCHEMA else _subsections(dotted)
        keys = [_dotted(s, k) for s in sections for k in SCHEMA[s]]
        return f"[{dotted}] is a section, not a key; its keys: {', '.join(keys)}"
    if section in SCHEMA:
        keys = [_dotted(section, k) for k in SCHEMA[section]]
        where = f"[{section}]" if section else "the top level"
        close = difflib.get_close_matches(dotted, keys, n=3, cutoff=0.6)
        hint = f" (did you mean {' or '.join(close)}?)" if close else ""
        return f"unknown key{hint}; the keys of {where}: {', '.join(keys)}"
    all_keys = [_dotted(s, k) for s in SCHEMA for k in SCHEMA[s]]
    close = difflib.get_close_matches(dotted, all_keys, n=3, cutoff=0.6)
    hint = f" (did you mean {' or '.join(close)}?)" if close else ""
    return (
        f"unknown section [{section}]{hint}; the sections: "
        + ", ".join(f"[{s}]" for s in SCHEMA if s)
        + " (and the top-level keys); `tractor-sim keys` lists every key"
    )


def parse_override(text: str) -> tuple[str, str, Any]:
    """``"a.b.key=value"`` -> ``(section, key, value)``; the value is read as TOML."""
    if "=" not in text:
        raise UserError(f"--set {text!r}: expected KEY=VALUE, e.g. speed_kmh=30")
    dotted, raw = (part.strip() for part in text.split("=", 1))
    if not dotted:
        raise UserError(
            f"--set {text!r}: no key before '='; expected KEY=VALUE, e.g. speed_kmh=30 "
            "(`tractor-sim keys` lists every key)"
        )
    section, key = _split(dotted)
    if section not in SCHEMA or key not in SCHEMA[section]:
        raise UserError(f"--set {dotted}: {_unknown_key_message(dotted)}")
    if not raw and SCHEMA[section][key].kind is not str:
        raise UserError(f"--set {dotted}=: no value after '='")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare word: a string
    return section, key, value


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: ``values[section][key]`` with defaults filled in (file units)."""

    values: dict[str, dict[str, Any]]
    source: str

    def __getitem__(self, dotted: str) -> Any:
        section, key = _split(dotted)
        return self.values[section][key]

    @property
    def name(self) -> str:
        """The scenario's name."""
        return str(self.values[""]["name"])

    @property
    def duration(self) -> float:
        """Simulated time (s)."""
        return float(self.values[""]["duration_s"])

    @property
    def settle(self) -> float:
        """Time (s) before the analysis window starts."""
        return float(self.values[""]["settle_s"])

    @property
    def speed(self) -> float:
        """Initial and target speed (m/s)."""
        return float(self.values[""]["speed_kmh"]) / 3.6

    def plan(self) -> str:
        """One line on what a run of this scenario will do: duration, speed, steering, brakes,
        terrain and runout (so that an empty file's 20 s standing still is no surprise)."""
        top, d, t = self.values[""], self.values["driver"], self.values["terrain"]
        speed = top["speed_kmh"]
        parts = [f"{self.duration:g} s at {speed:g} km/h" + (" (standing)" if not speed else "")]
        if d["speed_profile_kmh"]:
            parts[0] += " then " + ", ".join(
                f"{v:g} km/h at {t:g} s" for t, v in d["speed_profile_kmh"]
            )
        parts.append("straight" if d["steer"] == "none" else f"steering: {d['steer']}")
        if d["brake_time_s"] >= 0 and d["brake_torque_nm"] > 0:
            parts.append(f"braking {d['brake_torque_nm']:g} N m from {d['brake_time_s']:g} s")
        if d["parking_brake"]:
            parts.append("parking brake on")
        ground = {
            "flat": "flat ground",
            "bump": f"a {t['bump_height_m']:g} m {t['bump_shape']} bump at x = "
            f"{t['bump_position_m']:g} m",
            "iso8608": f"an ISO 8608 class {t['road_class']} road",
            "profile": f"the profile {t['profile_file']}",
        }[t["type"]]
        if t["grade_percent"] or t["cross_grade_percent"]:
            ground += (
                f", grade {t['grade_percent']:g} %, cross grade {t['cross_grade_percent']:g} %"
            )
        parts.append(f"on {ground}")
        runout = [
            f"{self.values[f'tyres.{axle}']['runout_mm']:g} mm runout on the {axle} tyres"
            for axle in ("front", "rear")
            if self.values[f"tyres.{axle}"]["runout_mm"]
        ]
        return f"{self.name}: " + ", ".join(parts + runout)

    def with_overrides(self, overrides: dict[str, Any] | list[str]) -> Scenario:
        """A copy with ``{"section.key": value}`` or ``["section.key=value", ...]`` applied."""
        values = copy.deepcopy(self.values)
        items = (
            [parse_override(o) for o in overrides]
            if isinstance(overrides, list)
            else [(*_split(k), v) for k, v in overrides.items()]
        )
        for section, key, value in items:
            if section not in SCHEMA or key not in SCHEMA[section]:
                raise UserError(f"{self.source}: unknown key {section}.{key}")
            values[section][key] = _check(f"{self.source} (override)", section, key, value)
        return Scenario(values, self.source)

    # ------------------------------------------------------------- building
    def tyres(self) -> tuple:
        """The four TyreParams (fl, fr, rl, rr) with the scenario's runout."""
        out = []
        for axle in ("front", "rear"):
            v = self.values[f"tyres.{axle}"]
            base = _load_tyre(v["file"], self.source, axle)
            left = math.radians(v["runout_phase_deg"])
            right = left + math.radians(v["right_phase_offset_deg"])
            for phase in (left, right):
                wrapped = math.atan2(math.sin(phase), math.cos(phase))
                out.append(
                    base.with_values(
                        **{
                            "geometry.runout_amplitude": v["runout_mm"] / 1000.0,
                            "geometry.runout_phase": wrapped,
                        }
                    )
                )
        return tuple(out)

    def driver(self) -> DriverConfig:
        """The driver configuration in SI units."""
        d = self.values["driver"]
        profile = [(0.0, self.speed)]
        for point in d["speed_profile_kmh"]:
            if (
                not isinstance(point, list)
                or len(point) != 2
                or not all(isinstance(p, NUMBER) for p in point)
            ):
                raise UserError(
                    f"{self.source}: driver.speed_profile_kmh must be [[t_s, v_kmh], ...]"
                )
            if point[0] <= profile[-1][0]:
                raise UserError(f"{self.source}: driver.speed_profile_kmh times must increase")
            profile.append((float(point[0]), float(point[1]) / 3.6))
        return DriverConfig(
            speed_profile=tuple(profile),
            speed_gain=d["speed_gain"],
            speed_integral_gain=d["speed_integral_gain"],
            torque_max=d["torque_max_nm"],
            power_max=d["power_max_kw"] * 1e3,
            four_wheel_drive=d["four_wheel_drive"],
            front_lead=d["front_lead"],
            steer=d["steer"],
            steer_time=d["steer_time_s"],
            steer_angle=math.radians(d["steer_angle_deg"]),
            steer_rate=math.radians(d["steer_rate_deg_s"]),
            steer_frequency=d["steer_frequency_hz"],
            steer_cycles=d["steer_cycles"],
            lane_offset=d["lane_offset_m"],
            lane_length=d["lane_length_m"],
            lane_start=d["lane_start_m"],
            preview_time=d["preview_s"],
            brake_time=math.inf if d["brake_time_s"] < 0 else d["brake_time_s"],
            brake_torque=d["brake_torque_nm"],
            brake_ramp=d["brake_ramp_s"],
            brake_front_share=d["brake_front_share"],
            parking_brake=d["parking_brake"],
            parking_torque=d["parking_torque_nm"],
        )

    def terrain(self, check: bool = True) -> terrain_mod.Terrain:
        """The terrain in SI units; ``check``: that it is long enough for the run."""
        t = self.values["terrain"]
        grade_x, grade_y = t["grade_percent"] / 100.0, t["cross_grade_percent"] / 100.0
        friction = t["friction_scale"]
        try:
            if t["type"] == "flat":
                return terrain_mod.flat(grade_x, grade_y, friction)
            if t["type"] == "bump":
                ground = terrain_mod.bump(
                    t["bump_position_m"],
                    t["bump_height_m"],
                    t["bump_length_m"],
                    shape=t["bump_shape"],
                    friction_scale=friction,
                )
            elif t["type"] == "iso8608":
                ground = terrain_mod.iso8608(
                    t["road_class"],
                    t["road_length_m"],
                    t["road_seed"],
                    coherence=t["coherence"],
                    dx=t["road_dx_m"],
                    friction_scale=friction,
                )
            else:
                if not t["profile_file"]:
                    raise UserError(f"{self.source}: terrain.profile_file is required for profile")
                ground = terrain_mod.profile_csv(t["profile_file"], friction_scale=friction)
        except terrain_mod.TerrainError as err:
            raise UserError(str(err)) from None
        if grade_x or grade_y:
            ground = terrain_mod.with_grade(ground, grade_x, grade_y)
        if check:
            self.check_reach(ground)
        return ground

    def reach(self) -> float:
        """How far (m) the tractor's front axle can travel in this run, from the start."""
        speeds = [abs(self.speed)] + [
            abs(point[1]) / 3.6
            for point in self.values["driver"]["speed_profile_kmh"]
            if isinstance(point, list) and len(point) == 2
        ]
        return max(speeds) * self.duration + 3.0  # wheelbase plus a little

    def check_reach(self, ground: terrain_mod.Terrain) -> None:
        """A road or measured profile must be long enough for the run: past its end the ground
        is flat, which would quietly end the excitation."""
        kind = self.values["terrain"]["type"]
        if kind not in ("iso8608", "profile"):
            return
        end = ground.x_extent[1]
        if self.reach() > end:
            fix = "terrain.road_length_m" if kind == "iso8608" else "duration_s or speed_kmh"
            raise UserError(
                f"{self.source}: the run reaches x = {self.reach():.0f} m ({self['speed_kmh']:g}"
                f" km/h for {self.duration:g} s) but the {kind} terrain ends at x = {end:.0f} m;"
                f" raise {fix}"
            )

    def pressure_programmes(self, tyres: tuple | None = None) -> tuple:
        """Each wheel's inflation pressure over time (fl, fr, rl, rr): ``(t_s, Pa)`` points
        from ``tyres.<axle>.pressure_bar`` (absent: the tyre file's nominal pressure) and
        ``pressure_programme_bar``; ``None`` for an axle that sets neither. Every pressure must
        lie within the tyre's tables over pressure (an error naming the key otherwise)."""
        tyres = tyres if tyres is not None else self.tyres()
        out: list = []
        for axle, tyre in (("front", tyres[0]), ("rear", tyres[2])):
            v = self.values[f"tyres.{axle}"]
            given, points = v["pressure_bar"], v["pressure_programme_bar"]
            if given is None and not points:
                out += [None, None]
                continue
            programme = [(0.0, tyre._pressure(None if given is None else given * 1e5))]
            key = f"tyres.{axle}.pressure_bar"
            if given is not None:
                _check_pressure(self.source, key, given, tyre)
            for point in points:
                key = f"tyres.{axle}.pressure_programme_bar"
                if (
                    not isinstance(point, list)
                    or len(point) != 2
                    or not all(isinstance(x, NUMBER) and not isinstance(x, bool) for x in point)
                ):
                    raise UserError(f"{self.source}: {key} must be [[t_s, bar], ...]")
                if point[0] <= programme[-1][0]:
                    raise UserError(f"{self.source}: {key} times must increase (from 0 s)")
                _check_pressure(self.source, key, point[1], tyre)
                programme.append((float(point[0]), float(point[1]) * 1e5))
            out += [tuple(programme)] * 2
        return tuple(out)

    def tractor(self) -> TractorConfig:
        """The tractor configuration: the ``tractor`` file with the ``tractor.<part>`` keys
        given in the scenario or by ``--set`` applied. (A relative path in a scenario file was
        resolved from the file's folder when it was read.)"""
        changes = {
            section.split(".", 1)[1]: {k: v for k, v in keys.items() if v is not None}
            for section, keys in self.values.items()
            if section.startswith("tractor.")
        }
        try:
            return load_tractor(self.values[""]["tractor"], {k: v for k, v in changes.items() if v})
        except UserError as err:
            raise UserError(f"{self.source}: tractor: {err}") from None

    def setup(self) -> TractorSetup:
        """The tractor of this scenario."""
        tyres = self.tyres()
        return TractorSetup(
            tyres,
            self.driver(),
            initial_speed=self.speed,
            tractor=self.tractor(),
            pressure=self.pressure_programmes(tyres),
        )

    def build(self, copies: int = 1, compiled: bool = True) -> Simulation:
        """The simulation: ``copies`` identical tractors in one model (each its own lane)."""
        v = self.values[""]
        return Simulation(
            [self.setup()] * copies,
            self.terrain(),
            timestep=v["timestep_s"],
            footprint_samples=v["footprint_samples"],
            compiled=compiled,
        )


def _split(dotted: str) -> tuple[str, str]:
    """``"tyres.rear.runout_mm"`` -> ``("tyres.rear", "runout_mm")``; top-level keys: ``""``."""
    section, _, key = dotted.rpartition(".")
    return section, key


def _check_pressure(source: str, key: str, bar: float, tyre) -> None:
    """A pressure (bar) a scenario asks for must lie within the tyre's tables over pressure."""
    low, high = tyre.pressure_range()
    if not math.isfinite(low):
        raise UserError(
            f"{source}: {key} = {bar:g} bar: the tyre file {tyre.source} has no tables over "
            "inflation pressure"
        )
    if not low <= bar * 1e5 <= high:
        raise UserError(
            f"{source}: {key} = {bar:g} bar is outside the tyre's tables; allowed "
            f"{low / 1e5:g} to {high / 1e5:g} bar ({tyre.source})"
        )


def _load_tyre(name: str, source: str, axle: str):
    try:
        return load_tyre(name)
    except ParameterError as err:
        raise UserError(f"{source}: tyres.{axle}.file: {err}") from None


def shipped_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``sims/scenarios``."""
    return shipped_files("sims", "scenarios")


def _resolved_path(value: str, base: Path) -> str:
    """A path written in a scenario file, relative to that file's folder ``base``. A shipped
    tyre's name (no folder, no ``.toml``, no such file beside the scenario) stays a name."""
    if not value or Path(value).is_absolute():
        return value
    looks_like_path = value.endswith((".toml", ".csv")) or "/" in value or "\\" in value
    if looks_like_path or (base / value).is_file():
        return str(base / value)
    return value


def scenario_from_dict(
    data: dict[str, Any], source: str = "<dict>", base: Path | None = None
) -> Scenario:
    """Validate parsed TOML and fill in defaults. ``base``: the folder relative file paths in
    ``data`` are resolved from (the scenario file's; None: used as given)."""
    flat_values = _flatten(data, source)
    values = {
        section: {
            key: copy.deepcopy(spec.default)
            if key not in flat_values[section]
            else _check(source, section, key, flat_values[section][key])
            for key, spec in keys.items()
        }
        for section, keys in SCHEMA.items()
    }
    if base is not None:
        for section, keys in SCHEMA.items():
            for key, spec in keys.items():
                if spec.path and key in flat_values[section]:
                    values[section][key] = _resolved_path(values[section][key], base)
    return Scenario(values, source)


def load_scenario(name_or_path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """A shipped scenario by name (``runout``) or a user's TOML file, with overrides.

    Relative file paths inside a user's file are read from that file's folder; paths given
    in ``overrides`` (the command line's ``--set``) from the working directory."""
    data, source = read_toml(name_or_path, "sims", "scenarios", "scenario", UserError)
    from_file = Path(name_or_path).suffix == ".toml" or Path(name_or_path).is_file()
    base = Path(source).parent if from_file else None  # as read_toml tells path from name
    if from_file and "name" not in data:  # a user's file without a name: its file name
        data = {"name": Path(source).stem, **data}
    scenario = scenario_from_dict(data, source, base)
    return scenario.with_overrides(overrides) if overrides else scenario
