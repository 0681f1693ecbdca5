"""JSON in and out: instances, plans and results.

Parsing is a pure function of text (``parse_*``); ``read_*`` only opens the file and
calls the parser, adding the file name to any error. The parser is strict: NaN and
Infinity, duplicate keys, unknown keys and wrong types are all errors that name the
field, never silently dropped or clamped.
"""

from __future__ import annotations

import difflib
import json
import math
import os
import stat
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mdcopt.errors import InputError
from mdcopt.instance import (
    Channel,
    ConstantEnergy,
    EnergyModel,
    Instance,
    RotaryWingEnergy,
    Task,
    Uav,
)
from mdcopt.outputs import write_text_atomic
from mdcopt.physics import wavelength_m
from mdcopt.plan import Plan
from mdcopt.result import Result

_UAV_KEYS = ("id", "x", "y", "altitude_m", "speed_mps", "battery_j", "coverage_radius_m")
_TASK_KEYS = ("id", "x", "y", "transmission_s", "deadline_s", "tx_power_w",
              "collection_radius_m")
_INSTANCE_KEYS = (
    "name", "uavs", "tasks", "coverage_radius_m", "comm_radius_m", "sinr_threshold_db",
    "channel", "energy", "collection_radius_m",
)
_CHANNEL_KEYS = ("carrier_hz", "wavelength_m", "antenna_gain", "noise_w", "interference_w",
                 "gain_form")
_CONSTANT_KEYS = ("model", "fly_power_w", "hover_power_w")
_ROTARY_KEYS = ("model", "blade_profile_power_w", "induced_power_w", "tip_speed_mps",
                "mean_induced_velocity_mps", "fuselage_drag_ratio", "air_density_kgpm3",
                "rotor_solidity", "rotor_disc_area_m2", "form")
ENERGY_MODELS = ("constant", "rotary-wing")


# ----- low-level JSON -----------------------------------------------------------------
def _nonfinite(name: str) -> float:
    # NaN and Infinity are let through to the field checks, which reject them by name.
    return float(name.replace("Infinity", "inf"))


class _Object(dict):
    """A decoded JSON object that remembers its first duplicate key (the error names
    its path when the object is read, where the path is known)."""

    duplicate: str | None = None


def _pairs_keeping_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = _Object()
    for key, value in pairs:
        if key in out and out.duplicate is None:
            out.duplicate = key
        out[key] = value
    return out


def _parse_int(text: str) -> int | float:
    # A number of hundreds of digits becomes inf (named by the field checks), not an
    # OverflowError or Python's digit limit.
    return int(text) if len(text) <= 18 else float(text)


def load_json(text: str) -> Any:
    """Parse JSON text; duplicate keys are an error, NaN/Infinity reach the field checks."""
    try:
        doc = json.loads(text, parse_constant=_nonfinite, parse_int=_parse_int,
                         object_pairs_hook=_pairs_keeping_duplicates)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})") from None
    except RecursionError:
        raise InputError("not valid JSON: nested too deeply") from None
    if isinstance(doc, _Object) and doc.duplicate is not None:
        raise InputError("duplicate key", doc.duplicate)
    return doc


def _obj(value: Any, path: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise InputError(f"must be an object, got {type(value).__name__}", path or None)
    duplicate = getattr(value, "duplicate", None)
    if duplicate is not None:
        raise InputError("duplicate key", f"{path}.{duplicate}" if path else duplicate)
    return value


def _check_keys(d: dict[str, Any], allowed: tuple[str, ...], path: str) -> None:
    for key in d:
        if key not in allowed:
            hint = difflib.get_close_matches(key, allowed, n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise InputError(f"unknown field{extra}", f"{path}{key}")


def _number(d: dict[str, Any], key: str, path: str, default: Any = ..., nullable: bool = False):
    if key not in d:
        if default is ...:
            raise InputError("missing", f"{path}{key}")
        return default
    value = d[key]
    if value is None:
        if nullable:
            return None
        raise InputError("must be a number, got null", f"{path}{key}")
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"must be a number, got {json.dumps(value)}", f"{path}{key}")
    if not math.isfinite(value):
        raise InputError(f"must be finite, got {value}", f"{path}{key}")
    return float(value)


def _string(d: dict[str, Any], key: str, path: str, default: Any = ...) -> str:
    if key not in d:
        if default is ...:
            raise InputError("missing", f"{path}{key}")
        return str(default)
    value = d[key]
    if not isinstance(value, str):
        raise InputError(f"must be a string, got {json.dumps(value)}", f"{path}{key}")
    return value


def _build(path: str, factory: Callable[..., Any], **kwargs: Any) -> Any:
    """Construct a dataclass, naming the field of any validation error by its path."""
    try:
        return factory(**kwargs)
    except InputError as exc:
        field = f"{path}{exc.field}" if exc.field else path.rstrip(".") or None
        raise InputError(exc.message, field) from None


# ----- instances ---------------------------------------------------------------------
def _parse_uav(d: Any, path: str) -> Uav:
    d = _obj(d, path.rstrip("."))
    _check_keys(d, _UAV_KEYS, path)
    return _build(
        path, Uav,
        id=_string(d, "id", path),
        x=_number(d, "x", path),
        y=_number(d, "y", path),
        altitude_m=_number(d, "altitude_m", path, Uav.altitude_m),
        speed_mps=_number(d, "speed_mps", path, Uav.speed_mps),
        battery_j=_number(d, "battery_j", path, None, nullable=True),
        coverage_radius_m=_number(d, "coverage_radius_m", path, None, nullable=True),
    )


def _parse_task(d: Any, path: str) -> Task:
    d = _obj(d, path.rstrip("."))
    _check_keys(d, _TASK_KEYS, path)
    return _build(
        path, Task,
        id=_string(d, "id", path),
        x=_number(d, "x", path),
        y=_number(d, "y", path),
        transmission_s=_number(d, "transmission_s", path),
        deadline_s=_number(d, "deadline_s", path, None, nullable=True),
        tx_power_w=_number(d, "tx_power_w", path, Task.tx_power_w),
        collection_radius_m=_number(d, "collection_radius_m", path, None, nullable=True),
    )


def _parse_channel(d: Any) -> Channel:
    path = "channel."
    if d is None:
        return Channel()
    d = _obj(d, "channel")
    _check_keys(d, _CHANNEL_KEYS, path)
    if "carrier_hz" in d and "wavelength_m" in d:
        raise InputError("give carrier_hz or wavelength_m, not both", "channel")
    kwargs: dict[str, Any] = {}
    if "carrier_hz" in d:
        carrier = _number(d, "carrier_hz", path)
        if carrier <= 0:
            raise InputError(f"must be > 0, got {carrier}", "channel.carrier_hz")
        kwargs["wavelength_m"] = wavelength_m(carrier)
    elif "wavelength_m" in d:
        kwargs["wavelength_m"] = _number(d, "wavelength_m", path)
    for key in ("antenna_gain", "noise_w", "interference_w"):
        if key in d:
            kwargs[key] = _number(d, key, path)
    if "gain_form" in d:
        kwargs["gain_form"] = _string(d, "gain_form", path)
    return _build(path, Channel, **kwargs)


def _parse_energy(d: Any) -> EnergyModel:
    path = "energy."
    if d is None:
        return ConstantEnergy()
    d = _obj(d, "energy")
    model = _string(d, "model", path, "constant")
    if model == "constant":
        _check_keys(d, _CONSTANT_KEYS, path)
        return _build(
            path, ConstantEnergy,
            fly_power_w=_number(d, "fly_power_w", path, ConstantEnergy.fly_power_w),
            hover_power_w=_number(d, "hover_power_w", path, ConstantEnergy.hover_power_w),
        )
    if model == "rotary-wing":
        _check_keys(d, _ROTARY_KEYS, path)
        kwargs = {k: _number(d, k, path) for k in _ROTARY_KEYS[1:-1] if k in d}
        if "form" in d:
            kwargs["form"] = _string(d, "form", path)
        return _build(path, RotaryWingEnergy, **kwargs)
    raise InputError(f"unknown energy model {model!r} (known: {', '.join(ENERGY_MODELS)})",
                     "energy.model")


def _list(value: Any, path: str) -> list[Any]:
    if not isinstance(value, list):
        raise InputError(f"must be a list, got {type(value).__name__}", path)
    return value


def instance_from_dict(doc: Any) -> Instance:
    """Build an :class:`Instance` from a decoded JSON document (see README)."""
    doc = _obj(doc, "")
    _check_keys(doc, _INSTANCE_KEYS, "")
    if "uavs" not in doc:
        raise InputError("missing", "uavs")
    if "tasks" not in doc:
        raise InputError("missing", "tasks")
    uavs = tuple(_parse_uav(u, f"uavs[{k}].") for k, u in enumerate(_list(doc["uavs"], "uavs")))
    tasks = tuple(
        _parse_task(t, f"tasks[{k}].") for k, t in enumerate(_list(doc["tasks"], "tasks"))
    )
    return _build(
        "", Instance,
        name=_string(doc, "name", "", "unnamed"),
        uavs=uavs,
        tasks=tasks,
        coverage_radius_m=_number(doc, "coverage_radius_m", "", None, nullable=True),
        comm_radius_m=_number(doc, "comm_radius_m", "", None, nullable=True),
        sinr_threshold_db=_number(doc, "sinr_threshold_db", "", None, nullable=True),
        channel=_parse_channel(doc.get("channel")),
        energy=_parse_energy(doc.get("energy")),
        collection_radius_m=_number(doc, "collection_radius_m", "", 0.0),
    )


def parse_instance(text: str) -> Instance:
    """Parse an instance from JSON text.

    Raises
    ------
    InputError
        Naming the field, for malformed JSON, missing or invalid fields.
    """
    return instance_from_dict(load_json(text))


def instance_to_dict(instance: Instance) -> dict[str, Any]:
    """The JSON document of ``instance``; :func:`instance_from_dict` inverts it."""
    ch = instance.channel
    energy: dict[str, Any]
    if isinstance(instance.energy, ConstantEnergy):
        energy = {"model": "constant", "fly_power_w": instance.energy.fly_power_w,
                  "hover_power_w": instance.energy.hover_power_w}
    else:
        energy = {"model": "rotary-wing"}
        energy.update({k: getattr(instance.energy, k) for k in _ROTARY_KEYS[1:]})
    return {
        "name": instance.name,
        "uavs": [
            {"id": u.id, "x": u.x, "y": u.y, "altitude_m": u.altitude_m, "speed_mps": u.speed_mps,
             "battery_j": u.battery_j, "coverage_radius_m": u.coverage_radius_m}
            for u in instance.uavs
        ],
        "tasks": [
            {"id": t.id, "x": t.x, "y": t.y, "transmission_s": t.transmission_s,
             "deadline_s": t.deadline_s, "tx_power_w": t.tx_power_w,
             # Written only where set: files without hover points keep their bytes.
             **({} if t.collection_radius_m is None
                else {"collection_radius_m": t.collection_radius_m})}
            for t in instance.tasks
        ],
        "coverage_radius_m": instance.coverage_radius_m,
        "comm_radius_m": instance.comm_radius_m,
        "sinr_threshold_db": instance.sinr_threshold_db,
        "channel": {"wavelength_m": ch.wavelength_m, "antenna_gain": ch.antenna_gain,
                    "noise_w": ch.noise_w, "interference_w": ch.interference_w,
                    "gain_form": ch.gain_form},
        "energy": energy,
        **({"collection_radius_m": instance.collection_radius_m}
           if instance.collection_radius_m else {}),
    }


def dumps(doc: Any) -> str:
    """Serialise a document the way every mdcopt file is written (stable bytes)."""
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


# ----- plans ---------------------------------------------------------------------------
def plan_from_dict(doc: Any, instance: Instance) -> Plan:
    """Build a :class:`Plan` from ``{"routes": {...}}``; a result document is a plan too."""
    doc = _obj(doc, "")
    if "routes" not in doc:
        raise InputError("missing", "routes")
    routes = _obj(doc["routes"], "routes")
    checked: dict[str, list[str]] = {}
    for uav, tasks in routes.items():
        tasks = _list(tasks, f"routes.{uav}")
        for k, task in enumerate(tasks):
            if not isinstance(task, str):
                raise InputError(f"must be a task id string, got {json.dumps(task)}",
                                 f"routes.{uav}[{k}]")
        checked[uav] = tasks
    points: dict[str, tuple[float, float]] = {}
    if doc.get("hover_points") is not None:
        given = _obj(doc["hover_points"], "hover_points")
        for task, xy in given.items():
            xy = _list(xy, f"hover_points.{task}")
            if len(xy) != 2 or not all(isinstance(v, int | float) and not isinstance(v, bool)
                                       and math.isfinite(v) for v in xy):
                raise InputError("must be [x, y], two finite numbers", f"hover_points.{task}")
            points[task] = (float(xy[0]), float(xy[1]))
    return Plan.from_routes(instance, checked, points)


def parse_plan(text: str, instance: Instance) -> Plan:
    """Parse a plan (or a result document) from JSON text, checked against ``instance``."""
    return plan_from_dict(load_json(text), instance)


# ----- files ---------------------------------------------------------------------------
MAX_INPUT_BYTES = 1 << 30
"""The largest input file read (1 GiB); the environment variable MDCOPT_MAX_INPUT_BYTES
sets another limit."""


def max_input_bytes() -> int:
    """The input size limit in force."""
    value = os.environ.get("MDCOPT_MAX_INPUT_BYTES")
    if value is None:
        return MAX_INPUT_BYTES
    try:
        return max(0, int(value))
    except ValueError:
        raise InputError(f"must be a whole number of bytes, got {value!r}",
                         "MDCOPT_MAX_INPUT_BYTES", "environment") from None


def read_input_text(path: str | Path) -> str:
    """The text of a regular file no larger than :func:`max_input_bytes` (a device, a
    FIFO or a folder is refused before anything is read).

    Raises
    ------
    InputError
        Naming the file and what is wrong.
    """
    source = str(path)
    limit = max_input_bytes()
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            raise InputError("is not a regular file", source=source)
        if info.st_size > limit:
            raise InputError(f"is {info.st_size:,} bytes, more than the limit of {limit:,} "
                             "(set MDCOPT_MAX_INPUT_BYTES to raise it)", source=source)
        with open(path, "rb") as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", source=source) from None
    if len(data) > limit:
        raise InputError(f"grew past the limit of {limit:,} bytes while read", source=source)
    try:
        return data.decode("utf-8-sig" if data.startswith(b"\xef\xbb\xbf") else "utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"cannot read: not UTF-8 text (byte {exc.start})",
                         source=source) from None


def _read_text(path: str | Path) -> str:
    return read_input_text(path)


def read_instance(path: str | Path) -> Instance:
    """Read an instance file (JSON); errors name the file and the field."""
    text = _read_text(path)
    try:
        return parse_instance(text)
    except InputError as exc:
        raise exc.with_source(str(path)) from None


def read_plan(path: str | Path, instance: Instance) -> Plan:
    """Read a plan or result file, checked against ``instance``."""
    text = _read_text(path)
    try:
        return parse_plan(text, instance)
    except InputError as exc:
        raise exc.with_source(str(path)) from None


def write_json(path: str | Path, doc: Any) -> None:
    """Write a document with :func:`dumps`, through a temporary file and a rename."""
    write_text_atomic(path, dumps(doc))


def result_to_json(result: Result) -> str:
    """The result document as JSON text."""
    return dumps(result.to_dict())
