"""Typed, frozen, validated scenario configuration (pydantic models).

highway-env configures an env with a plain dict that is shallow-updated, so a typo is
silently ignored. Here every env has a frozen pydantic model: unknown keys are refused
(listing the valid ones, with a did-you-mean), every value is checked for its type and
range, and every failure is a :class:`ConfigError` whose message names the field (a
dotted path for nested fields, ``[i]`` for an element), what was expected and what was
given.

Input rules:

* numbers: an int is accepted where a float is expected; NaN and infinities never are;
* integer fields (counts such as ``lanes``) take integers only, so ``3.0`` is refused
  (a count written as a float is more likely a slip than a convenience); the exception is
  ``simulation_frequency_hz``, which accepts integral floats such as ``5.0``;
* booleans: only ``True`` / ``False``; strings such as ``"False"`` and the ints 0 and 1
  are refused;
* numpy scalars (``np.float32``, ``np.int64``, ``np.bool_``, 0-d arrays) count as the
  Python value; lists and numpy arrays are accepted where a tuple is expected and stored
  as tuples, so configs stay hashable;
* a scalar is never taken for a one-element tuple, nor a one-element list for a scalar;
* string options are ``Literal`` choices.

Some defaults follow other fields: the ambulance entry window ``ev_entry_time_s`` is
(0.1, 0.3) x ``horizon_s`` unless given, so a short horizon works without setting it.
Rules between fields (``max_green_s >= min_green_s``, value counts that depend on the
network size, a grid trip the ambulance can drive) are checked when the config is built,
and their messages name every field involved.

``json_schema(env_id)`` returns the JSON Schema of an env's config (defaults, bounds,
units in the descriptions). ``reset(options={"config": {...}})`` changes the config of
one episode only and may not change the observation or action space.

>>> IntersectionConfig.from_dict({"lanes": 7})
Traceback (most recent call last):
...
evcorridor.errors.ConfigError: config field 'lanes' = 7 is out of range; allowed: [2, 4]
>>> IntersectionConfig.from_dict({"horizon_s": 120}).ev_entry_time_s  # follows the horizon
(12.0, 36.0)
"""

from __future__ import annotations

import difflib
import functools
from collections.abc import Mapping
from dataclasses import FrozenInstanceError, replace
from typing import Annotated, Any, ClassVar, Literal, NoReturn, TypeVar, get_args

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from evcorridor.errors import ConfigError

APPROACHES: tuple[str, ...] = ("N", "E", "S", "W")
"""Approach names, in the order used by every per-approach array (clockwise)."""

TURNS: tuple[str, ...] = ("L", "T", "R")
"""Turn names: left, through, right; index = turn code in the core."""

Approach = Literal["N", "E", "S", "W"]
Movement = Literal["NL", "NT", "NR", "EL", "ET", "ER", "SL", "ST", "SR", "WL", "WT", "WR"]
IdmPreset = Literal["urban", "highway-env"]
ActionMode = Literal["operator", "raw"]
DemandProfile = Literal["flat", "am_peak"]
WeatherName = Literal["clear", "rain", "snow"]
PedestrianInterval = Literal["concurrent", "exclusive"]
SensingPreset = Literal["perfect", "default", "camera", "siren", "v2i"]
"""Names of :data:`evcorridor.sensing.presets.SENSING_PRESETS` (a test keeps them equal)."""

DEMAND_PROFILES: tuple[str, ...] = get_args(DemandProfile)
WEATHER: tuple[str, ...] = get_args(WeatherName)
SENSING_PRESET_NAMES: tuple[str, ...] = get_args(SensingPreset)

# Element types of tuple fields: a bound per element.
Ratio = Annotated[float, Field(ge=0.0, le=1.0)]
ENTRY_TIME_MAX_S = 7200.0
EntryTime = Annotated[float, Field(ge=0.0, le=ENTRY_TIME_MAX_S)]
Vph3000 = Annotated[float, Field(ge=0.0, le=3000.0)]
Bearing = Annotated[float, Field(ge=0.0, le=360.0)]  # compass bearing, clockwise from north [deg]
COMPASS_BEARINGS = (0.0, 90.0, 180.0, 270.0)  # the arms N, E, S, W of a right-angled junction [deg]
Vph2000 = Annotated[float, Field(ge=0.0, le=2000.0)]
Spacing = Annotated[float, Field(ge=150.0, le=400.0)]
GridJunction = Annotated[int, Field(ge=-25, le=24)]  # 5 x 5 junctions at most; negative counts from the last
LaneCount = Annotated[int, Field(ge=2, le=4)]  # lanes per road and direction (lane 0 the emergency lane)
SideStreets = Literal["NS", "N", "S"]

C = TypeVar("C", bound="ConfigBase")


def _plain(value: Any) -> Any:
    """Return ``value`` with numpy scalars as Python scalars and lists / arrays as tuples."""
    if isinstance(value, np.ndarray):
        value = value.tolist()  # a 0-d array gives its scalar
    elif isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return tuple(_plain(v) for v in value)
    return value


class _ConfigMeta(type(BaseModel)):
    """Turns pydantic's ValidationError into ConfigError when a config class is called.

    A metaclass rather than an ``__init__`` override: pydantic validates nested configs
    through ``__init__`` when a class defines one, which would lose the parent's path.
    """

    def __call__(cls, **data: Any) -> Any:
        try:
            return super().__call__(**data)
        except ValidationError as exc:
            raise _config_error(cls, exc, data) from None


class ConfigBase(BaseModel, metaclass=_ConfigMeta):
    """Shared mechanics: strict validation, friendly errors, dict round trip.

    Subclasses declare fields with ``Field(default, ge=..., le=..., description="... [unit]")``;
    nested config fields are built from nested mappings.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False)

    RANGE_NOTES: ClassVar[dict[str, str]] = {}
    """Why a field's range is what it is; added to out-of-range messages."""

    @model_validator(mode="before")
    @classmethod
    def _plain_input(cls, data: Any) -> Any:
        return {k: _plain(v) for k, v in data.items()} if isinstance(data, Mapping) else data

    def __setattr__(self, name: str, value: Any) -> None:
        raise FrozenInstanceError(f"{type(self).__name__} is frozen; use .replace({name}=...)")

    @classmethod
    def field_names(cls) -> list[str]:
        """Return the valid configuration keys, in declaration order."""
        return list(cls.model_fields)

    @classmethod
    def from_dict(cls: type[C], data: Mapping[str, Any] | None = None) -> C:
        """Return a config built from defaults updated by ``data`` (strict keys and values)."""
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise ConfigError(f"config for {cls.__name__} must be a mapping of keys to values, got {_show(data)}")
        bad = [k for k in data if not isinstance(k, str)]
        if bad:
            raise ConfigError(_unknown_keys_message(cls, (), [repr(k) for k in bad]))
        return cls(**data)

    def to_dict(self) -> dict[str, Any]:
        """Return the config as plain data (tuples; nested configs as dicts)."""
        return self.model_dump()

    def replace(self: C, **changes: Any) -> C:
        """Return a copy with ``changes`` applied, validated like ``from_dict``.

        Fields this config took from defaults (or derived, like the ambulance entry
        window) are derived again from the changed values.
        """
        explicit = {name: getattr(self, name) for name in self.model_fields_set}
        return type(self).from_dict({**explicit, **changes})


# ------------------------------------------------------------------ error messages
def _short(value: Any, limit: int = 60) -> str:
    """Return the repr of ``value``, cut to ``limit`` characters (10**400 has 401 digits)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _show(value: Any) -> str:
    """Return a short repr of ``value`` with its type name."""
    return f"{_short(value)} ({type(value).__name__})"


def _path(loc: tuple) -> str:
    """Return a field path like ``reward_weights.ev_delay`` or ``demand_vph[0]``."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _given(data: Any, loc: tuple, fallback: Any) -> Any:
    """Return the value at ``loc`` in the input as the user gave it (before normalisation)."""
    node = data
    for part in loc:
        if isinstance(part, str) and isinstance(node, Mapping) and part in node:
            node = node[part]
        elif isinstance(part, str) and isinstance(node, ConfigBase):
            node = getattr(node, part)
        elif isinstance(part, int) and isinstance(node, (list, tuple, np.ndarray)) and -len(node) <= part < len(node):
            node = node[part]
        else:
            return fallback
    return node


@functools.cache
def _schema(model: type[ConfigBase]) -> dict[str, Any]:
    return model.model_json_schema()


def _resolve(root: dict[str, Any], node: dict[str, Any]) -> dict[str, Any]:
    while "$ref" in node:
        node = root["$defs"][node["$ref"].split("/")[-1]]
    return node


def _schema_at(model: type[ConfigBase], loc: tuple) -> dict[str, Any]:
    """Return the JSON subschema of the field or element at ``loc`` ({} if none)."""
    root = _schema(model)
    node = root
    for part in loc:
        node = _resolve(root, node)
        if isinstance(part, str):
            node = node.get("properties", {}).get(part, {})
        elif "prefixItems" in node:
            items = node["prefixItems"]
            node = items[part] if 0 <= part < len(items) else {}
        else:
            node = node.get("items", {})
    return _resolve(root, node)


def _model_at(model: type[ConfigBase], loc: tuple) -> type[ConfigBase]:
    """Return the (nested) config class at field path ``loc``."""
    for part in loc:
        info = model.model_fields.get(part) if isinstance(part, str) else None
        if info is None or not (isinstance(info.annotation, type) and issubclass(info.annotation, ConfigBase)):
            break
        model = info.annotation
    return model


def _bounds(schema: dict[str, Any]) -> str:
    lo, hi = schema.get("minimum"), schema.get("maximum")
    return f"[{lo}, {hi}]" if lo is not None or hi is not None else ""


def _expected(schema: dict[str, Any]) -> str:
    """Return a phrase for what ``schema`` accepts, e.g. 'a number in [0.0, 1.0]'."""
    kind = schema.get("type")
    if "enum" in schema:
        return "one of " + ", ".join(repr(v) for v in schema["enum"])
    if kind in ("number", "integer"):
        bounds = _bounds(schema)
        return ("a number" if kind == "number" else "an integer") + (f" in {bounds}" if bounds else "")
    if kind == "boolean":
        return "True or False"
    if kind == "string":
        return "a string"
    if kind == "array":
        n_min, n_max = schema.get("minItems", 0), schema.get("maxItems")
        if n_min == n_max:
            count = f"a list of {n_min} value" + ("s" if n_min != 1 else "")
        else:
            count = f"a list of at least {n_min} value" + ("s" if n_min != 1 else "") if n_min else "a list"
        items = schema.get("prefixItems")
        if items and any(i != items[0] for i in items):
            return f"{count} ({', '.join(_expected(i) for i in items)})"
        item = items[0] if items else schema.get("items", {})
        return f"{count}, each {_expected(item)}" if item else count
    if kind == "object":
        return f"a mapping of {schema.get('title', '')} keys".replace("  ", " ")
    return "a valid value"


def _unknown_keys_message(model: type[ConfigBase], parent: tuple, keys: list[str]) -> str:
    valid = model.field_names()
    hints = []
    for k in keys:
        close = difflib.get_close_matches(k, valid, n=1)
        hints.append(f"'{k}'" + (f" (did you mean '{close[0]}'?)" if close else ""))
    where = f"'{_path(parent)}' ({model.__name__})" if parent else model.__name__
    return f"unknown config key(s) for {where}: {', '.join(hints)}; valid keys: {', '.join(valid)}"


_RANGE_ERRORS = ("greater_than_equal", "less_than_equal", "greater_than", "less_than", "finite_number")
_LENGTH_ERRORS = ("too_short", "too_long")


def _message(model: type[ConfigBase], err: dict[str, Any], data: Mapping[str, Any]) -> str:
    """Return the message of one pydantic error: field path, what is expected, what was given."""
    kind, loc = err["type"], tuple(err["loc"])
    if kind == "value_error":
        cause = err.get("ctx", {}).get("error")
        return str(cause) if isinstance(cause, ConfigError) else f"config field '{_path(loc)}': {err['msg']}"
    if kind == "missing" and loc and isinstance(loc[-1], int):
        kind, loc = "too_short", loc[:-1]  # a fixed-length tuple given too few values
    path, schema = _path(loc), _schema_at(model, loc)
    given = _given(data, loc, err["input"])
    if kind in _RANGE_ERRORS or (kind == "float_type" and isinstance(given, int) and not isinstance(given, bool)):
        # an int that fails float conversion is too large for a float
        what = "is not a finite number" if kind == "finite_number" else "is out of range"
        note = _model_at(model, loc[:-1]).RANGE_NOTES.get(str(loc[-1]), "") if loc else ""
        return f"config field '{path}' = {_short(given)} {what}; allowed: {_bounds(schema)}" + (
            f" ({note})" if note else ""
        )
    if kind in _LENGTH_ERRORS:
        n = len(given) if hasattr(given, "__len__") else "?"
        return f"config field '{path}' must be {_expected(schema)}, got {n} values: {_show(given)}"
    if kind == "literal_error":
        shown = _short(given) if isinstance(given, str) else _show(given)
        return f"config field '{path}' = {shown}; allowed: {', '.join(repr(v) for v in schema.get('enum', ()))}"
    return f"config field '{path}' must be {_expected(schema)}, got {_show(given)}"


def _config_error(model: type[ConfigBase], exc: ValidationError, data: Mapping[str, Any]) -> ConfigError:
    """Return one ConfigError describing every problem pydantic found."""
    messages: list[str] = []
    unknown: dict[tuple, list[str]] = {}
    errors = exc.errors()
    bad_elements = {tuple(e["loc"][:-1]) for e in errors if e["loc"] and isinstance(e["loc"][-1], int)}
    for err in errors:
        loc = tuple(err["loc"])
        if err["type"] in _LENGTH_ERRORS and loc in bad_elements:
            continue  # pydantic counts only the valid elements: the element's own error says it all
        if err["type"] == "extra_forbidden":
            unknown.setdefault(loc[:-1], []).append(str(loc[-1]))
            continue
        msg = _message(model, err, data)
        if msg not in messages:
            messages.append(msg)
    for parent, keys in unknown.items():
        messages.insert(0, _unknown_keys_message(_model_at(model, parent), parent, keys))
    return ConfigError("; ".join(messages))


def _fail(message: str) -> NoReturn:
    """Raise a cross-field error from a validator (pydantic keeps it as the cause)."""
    raise ConfigError(message)


def _check_ratios(name: str, ratios: tuple[float, ...]) -> None:
    if abs(sum(ratios) - 1.0) > 1e-6:
        _fail(
            f"config field '{name}' = {ratios!r} must be (left, through, right) summing to 1, sums to {sum(ratios):.6g}"
        )


def _check_count(name: str, values: tuple, allowed: tuple[int, ...], why: str) -> None:
    if len(values) not in allowed:
        counts = " or ".join(str(n) for n in dict.fromkeys(allowed))
        _fail(f"config field '{name}' needs {counts} values ({why}), got {len(values)}: {values!r}")


# ------------------------------------------------------------------ configs
class RewardWeights(ConfigBase):
    """Weights of the reward components (reward = -sum(weight * component))."""

    # The v2 defaults price the leaderboard's score (evcorridor.learning.reward_check): one second of
    # ambulance delay against 1,000 vehicle-seconds of everybody else's, no separate queue term (the
    # score has none; queues already cost their delay). v1's were 1.0 / 0.02 / 0.01 / 0.1.
    ev_delay: float = Field(20.0, ge=0.0, le=1e3, description="per second the ambulance lost this step [s/s]")
    others_delay: float = Field(
        0.02, ge=0.0, le=1e3, description="per vehicle-second lost by ordinary vehicles [1/(veh s)]"
    )
    queue: float = Field(0.0, ge=0.0, le=1e3, description="per queued vehicle, at the end of the step [1/veh]")
    switch: float = Field(0.1, ge=0.0, le=1e3, description="per phase change started [1/switch]")


class RewardWeightsV1(RewardWeights):
    """The reward weights of the ``-v1`` ids, with v1's defaults (their dynamics are v2's)."""

    ev_delay: float = Field(1.0, ge=0.0, le=1e3, description="per second the ambulance lost this step [s/s]")
    queue: float = Field(0.01, ge=0.0, le=1e3, description="per queued vehicle, at the end of the step [1/veh]")


V1_REWARD_WEIGHTS = RewardWeightsV1()
"""The default reward weights of the ``-v1`` ids."""


def default_entry_window(horizon_s: float) -> tuple[float, float]:
    """Return the default ambulance entry window for ``horizon_s``: (0.1, 0.3) x horizon [s]."""
    return (min(0.1 * horizon_s, ENTRY_TIME_MAX_S), min(0.3 * horizon_s, ENTRY_TIME_MAX_S))


class TrafficConfig(ConfigBase):
    """Fields every env shares: signals, vehicles, the ambulance, the episode, sensing, the reward."""

    speed_limit_mps: float = Field(13.9, ge=3.0, le=35.0, description="speed limit (13.9 = 50 km/h) [m/s]")
    turn_lateral_accel_mps2: float = Field(
        3.0, ge=0.5, le=8.0, description="lateral acceleration setting turn speed sqrt(a * radius) [m/s2]"
    )
    phases: tuple[tuple[Movement, ...], ...] = Field(
        (),
        description="signal phases, each a list of movements (approach + turn, e.g. 'NT'); "
        "empty: NS through+right, NS left, EW through+right, EW left",
    )
    min_green_s: float = Field(5.0, ge=1.0, le=120.0, description="minimum green [s]")
    yellow_s: float = Field(3.0, ge=2.0, le=6.0, description="yellow interval on every change [s]")
    all_red_s: float = Field(2.0, ge=0.0, le=6.0, description="all-red interval after yellow [s]")
    idm_preset: IdmPreset = Field("urban", description="'urban' (calibrated) or 'highway-env' (IDMVehicle's constants)")
    vehicle_length_m: float = Field(5.0, ge=2.0, le=20.0, description="length of ordinary vehicles [m]")
    ev_speed_factor: float = Field(1.3, ge=0.5, le=3.0, description="ambulance desired speed / speed limit")
    ev_red_crawl_speed_mps: float = Field(5.0, ge=0.5, le=15.0, description="max ambulance speed crossing on red [m/s]")
    ev_yield_distance_m: float = Field(
        100.0, ge=0.0, le=500.0, description="vehicles this far ahead of the ambulance yield [m]"
    )
    ev_entry_time_s: tuple[EntryTime, EntryTime] = Field(
        (30.0, 90.0),
        description="ambulance entry: seeded uniform (min, max) after the warm-up; default (0.1, 0.3) x horizon_s [s]",
    )
    horizon_s: float = Field(300.0, ge=10.0, le=36000.0, description="decisions, one simulated second apart [s]")
    warmup_s: float = Field(
        120.0, ge=0.0, le=3600.0, description="simulated under the default plan before the first decision [s]"
    )
    simulation_frequency_hz: int = Field(
        5,
        ge=2,
        le=50,
        description="core substeps per simulated second, an integer (5.0 accepted); 1 is too coarse for safe junction "
        "entry [1/s]",
    )
    halt_speed_mps: float = Field(
        0.1, ge=0.0, le=2.0, description="'queued' below this speed (SUMO / sumo-rl convention) [m/s]"
    )
    # what controllers observe (every env): a preset, and overrides of its main numbers
    sensing: SensingPreset = Field(
        "default",
        description="sensing preset (evcorridor.sensing.presets): 'default' noisy detectors, 'perfect' ground truth",
    )
    detector_noise_std_veh: float = Field(
        -1.0, ge=-1.0, le=50.0, description="std of the lane count and queue noise; -1: the preset's [veh]"
    )
    ev_detection_precision: float = Field(
        -1.0, ge=-1.0, le=1.0, description="share of ambulance reports that are real; -1: the preset's, else 0.1 .. 1"
    )
    ev_detection_recall: float = Field(
        -1.0, ge=-1.0, le=1.0, description="share of ambulance approaches detected; -1: the preset's, else 0 .. 1"
    )
    ev_detection_range_m: float = Field(
        -1.0, ge=-1.0, le=1e6, description="ambulance detection range upstream of the line; -1: the preset's [m]"
    )
    ev_detection_latency_s: float = Field(
        -1.0, ge=-1.0, le=60.0, description="from entering range to the first report; -1: the preset's [s]"
    )
    demand_profile: DemandProfile = Field(
        "flat", description="'flat' or 'am_peak' (ramps up to 1.5x and back within the episode)"
    )
    weather: WeatherName = Field("clear", description="'clear', 'rain' or 'snow' (lower speeds, longer headways)")
    reward_weights: RewardWeights = Field(RewardWeights(), description="weights of the reward components")
    trip_records: bool = Field(
        False,
        description="keep a record of every trip (SUMO tripinfo style): env.unwrapped.trip_records() and "
        "info['trips'] on the last step",
    )
    # rendering only: none of these change the simulation
    camera: Literal["fit", "follow"] = Field(
        "fit", description="what render() shows: 'fit' the whole network, 'follow' a square around the ambulance"
    )
    camera_radius_m: float = Field(
        120.0, ge=30.0, le=1000.0, description="half the side of the square a following camera shows [m]"
    )
    video_frames_per_s: int = Field(
        5,
        ge=1,
        le=50,
        description="frames per simulated second while a video records or a window shows, at most one per substep "
        "(1: one per step); videos play in real time [1/s]",
    )

    RANGE_NOTES: ClassVar[dict[str, str]] = {
        "simulation_frequency_hz": "at 1 Hz the ambulance moves about 18 m per substep, too coarse for safe junction "
        "entry and stopping at the line",
    }

    # -1 keeps the preset's value; otherwise the detector model's own lower bound applies
    SENSING_OVERRIDE_MIN: ClassVar[dict[str, float]] = {
        "detector_noise_std_veh": 0.0,
        "ev_detection_precision": 0.1,
        "ev_detection_recall": 0.0,
        "ev_detection_range_m": 1.0,
        "ev_detection_latency_s": 0.0,
    }

    @field_validator("simulation_frequency_hz", mode="before")
    @classmethod
    def _whole_frequency(cls, value: Any) -> Any:
        # a fractional frequency would silently change the 1 s decision step (1.5 Hz gives 1.333 s)
        if isinstance(value, float):
            if not value.is_integer():
                _fail(
                    f"config field 'simulation_frequency_hz' = {value!r} must be a whole number of substeps per "
                    "second: a fractional frequency would change the 1 s decision step"
                )
            return int(value)
        return value

    @model_validator(mode="after")
    def _entry_window(self) -> TrafficConfig:
        window = self.ev_entry_time_s
        if window[0] > window[1]:
            _fail(f"config field 'ev_entry_time_s' must be (min, max) with min <= max, got {window!r}")
        if "ev_entry_time_s" not in self.model_fields_set:
            # derived, so a short horizon works without setting the window; (30, 90) at 300 s
            object.__setattr__(self, "ev_entry_time_s", default_entry_window(self.horizon_s))
        elif window[1] >= self.horizon_s:
            given = "'horizon_s'" if "horizon_s" in self.model_fields_set else "'horizon_s' (default)"
            _fail(
                f"config field 'ev_entry_time_s' = {window!r} must end before horizon_s = {self.horizon_s} "
                f"(fields 'ev_entry_time_s' and {given}): lower ev_entry_time_s, raise horizon_s, or leave "
                "ev_entry_time_s unset for (0.1, 0.3) x horizon_s"
            )
        return self

    @model_validator(mode="after")
    def _sensing_overrides(self) -> TrafficConfig:
        for name, lo in self.SENSING_OVERRIDE_MIN.items():
            value = getattr(self, name)
            if value != -1.0 and value < lo:
                _fail(f"config field '{name}' = {value}; allowed: -1 (the preset's value) or >= {lo}")
        return self

    @property
    def dt(self) -> float:
        """Return the core time step [s]."""
        return 1.0 / self.simulation_frequency_hz


class IntersectionConfig(TrafficConfig):
    """Configuration of ``EVCorridor/Intersection-v2``."""

    lanes: int = Field(3, ge=2, le=4, description="lanes per approach and per exit; lane 0 is the median (left) lane")
    approach_length_m: float = Field(250.0, ge=50.0, le=2000.0, description="stop line to network entry [m]")
    exit_length_m: float = Field(150.0, ge=30.0, le=1000.0, description="junction box to network exit [m]")
    demand_vph: tuple[Vph3000, Vph3000, Vph3000, Vph3000] = Field(
        (900.0, 600.0, 900.0, 600.0), description="demand per approach N, E, S, W [veh/h]"
    )
    turn_ratios: tuple[Ratio, Ratio, Ratio] = Field((0.15, 0.70, 0.15), description="left, through, right; sum 1")
    ev_approaches: tuple[Approach, ...] = Field(
        APPROACHES, min_length=1, description="approaches the ambulance may come from (seeded choice)"
    )
    ev_turn: Literal["L", "T", "R", "random"] = Field("T", description="ambulance turn; 'random': by turn_ratios")
    arm_headings_deg: tuple[Bearing, Bearing, Bearing, Bearing] = Field(
        COMPASS_BEARINGS,
        description="compass bearing each arm N, E, S, W points along, clockwise in that order (a skewed "
        "junction; a left or right turn must bend 30-150 deg, a through movement at most 60) [deg]",
    )

    @model_validator(mode="after")
    def _intersection_rules(self) -> IntersectionConfig:
        _check_ratios("turn_ratios", self.turn_ratios)
        if self.arm_headings_deg != COMPASS_BEARINGS:
            from evcorridor.network.spec import ArmSpec, JunctionSpec, check_headings  # (it imports this module)

            arm = ArmSpec(1, 1, -1, 1.0, 1.0)
            arms = tuple(replace(arm, heading_deg=b) for b in self.arm_headings_deg)
            try:
                check_headings(
                    f"config field 'arm_headings_deg' = {self.arm_headings_deg!r}", JunctionSpec(0.0, 0.0, arms)
                )  # type: ignore[arg-type]
            except ConfigError as err:
                _fail(str(err))
        return self


class NetworkConfig(TrafficConfig):
    """Fields of the multi-junction envs (corridor, grid, arterial): network, actuated control, what-if options."""

    spacing_m: tuple[Spacing, ...] = Field(
        (250.0,), min_length=1, description="junction spacing: one value for all links, or one per link [m]"
    )
    exit_length_m: float = Field(100.0, ge=30.0, le=1000.0, description="boundary exits [m]")
    action_mode: ActionMode = Field(
        "operator", description="'operator': Discrete interventions; 'raw': MultiDiscrete of everything"
    )
    green_wave_junctions: int = Field(3, ge=1, le=8, description="junctions ahead of the ambulance a green wave covers")
    max_green_s: float = Field(
        45.0, ge=5.0, le=180.0, description="actuated timing: longest green while demand persists [s]"
    )
    detection_zone_m: float = Field(
        40.0, ge=5.0, le=200.0, description="actuated timing: demand = vehicles this close to the line [m]"
    )
    reserved_lane: bool = Field(False, description="lane 0 of the arterial reserved for buses and emergency vehicles")
    parking_zone_m: float = Field(
        0.0, ge=0.0, le=150.0, description="parked cars in the arterial curb lane this far upstream; 0 or >= 40 [m]"
    )
    pedestrian_phases: bool = Field(
        False, description="walk intervals at green start; turning traffic yields to pedestrians"
    )
    pedestrian_interval: PedestrianInterval = Field(
        "concurrent",
        description="with pedestrian_phases: 'concurrent' (synchronized: pedestrians walk with the parallel "
        "vehicle phase, turning traffic yields) or 'exclusive' (every movement red while they cross)",
    )
    emissions: bool = Field(True, description="fuel and CO2 of ordinary traffic (SUMO's HBEFA3 PC_G_EU4)")

    @model_validator(mode="after")
    def _network_rules(self) -> NetworkConfig:
        if self.max_green_s < self.min_green_s:
            _fail(
                f"config fields 'max_green_s' = {self.max_green_s} and 'min_green_s' = {self.min_green_s}: "
                "max_green_s must be >= min_green_s; raise max_green_s or lower min_green_s"
            )
        if self.pedestrian_interval == "exclusive" and not self.pedestrian_phases:
            _fail(
                "config field 'pedestrian_interval' = 'exclusive' needs pedestrian_phases = true "
                "(there is no walk interval without pedestrian phases)"
            )
        if 0.0 < self.parking_zone_m < 40.0:
            _fail(
                f"config field 'parking_zone_m' = {self.parking_zone_m}: parking starts 25 m before the line; "
                "use 0 or >= 40"
            )
        return self


class LatticeConfig(NetworkConfig):
    """Networks of identical four-arm junctions on a lattice (corridor, grid): one lane count for every road."""

    lanes: int = Field(3, ge=2, le=4, description="lanes per road and direction; lane 0 is the median lane")


class CorridorConfig(LatticeConfig):
    """Configuration of ``EVCorridor/Corridor-v2``: an arterial W-E through ``junctions`` signals."""

    junctions: int = Field(4, ge=2, le=8, description="signalized junctions along the arterial")
    arterial_entry_length_m: float = Field(250.0, ge=50.0, le=2000.0, description="arterial boundary approaches [m]")
    side_entry_length_m: float = Field(150.0, ge=50.0, le=2000.0, description="side-street boundary approaches [m]")
    arterial_demand_vph: tuple[Vph3000, Vph3000] = Field((1000.0, 1000.0), description="W and E entries [veh/h]")
    side_demand_vph: tuple[Vph2000, ...] = Field(
        (250.0,), min_length=1, description="each side-street entry, or one per entry (N, S per junction) [veh/h]"
    )
    arterial_turn_ratios: tuple[Ratio, Ratio, Ratio] = Field((0.1, 0.8, 0.1), description="left, through, right")
    side_turn_ratios: tuple[Ratio, Ratio, Ratio] = Field((0.2, 0.6, 0.2), description="left, through, right")
    ev_origin: Literal["W", "E"] = Field("W", description="arterial end the ambulance enters")
    ev_incident_segment: int = Field(
        -1, ge=-1, le=6, description="destination: -1 the far end; k: on link k (0 .. junctions - 2)"
    )
    ev_incident_offset_m: float = Field(100.0, ge=0.0, le=400.0, description="incident distance along that link [m]")

    @model_validator(mode="after")
    def _corridor_rules(self) -> CorridorConfig:
        k = self.junctions
        _check_ratios("arterial_turn_ratios", self.arterial_turn_ratios)
        _check_ratios("side_turn_ratios", self.side_turn_ratios)
        _check_count("spacing_m", self.spacing_m, (1, k - 1), f"one, or one per link with junctions = {k}")
        _check_count("side_demand_vph", self.side_demand_vph, (1, 2 * k), f"one, or N and S per junction for {k}")
        if self.ev_incident_segment > k - 2:
            _fail(
                f"config fields 'ev_incident_segment' = {self.ev_incident_segment} and 'junctions' = {k}: "
                f"allowed segments are -1 .. {k - 2}; lower ev_incident_segment or add junctions"
            )
        return self


class GridConfig(LatticeConfig):
    """Configuration of ``EVCorridor/Grid-v2``: ``rows`` x ``cols`` signalized junctions."""

    rows: int = Field(3, ge=1, le=5, description="junction rows")
    cols: int = Field(3, ge=2, le=5, description="junction columns")
    spacing_m: tuple[Spacing, ...] = Field(
        (200.0,), min_length=1, description="one value: every link; else cols-1 values then rows-1 values [m]"
    )
    entry_length_m: float = Field(150.0, ge=50.0, le=2000.0, description="boundary approaches [m]")
    demand_vph: tuple[Vph2000, ...] = Field(
        (300.0,), min_length=1, description="each boundary entry, or one value per entry [veh/h]"
    )
    turn_ratios: tuple[Ratio, Ratio, Ratio] = Field((0.15, 0.7, 0.15), description="left, through, right")
    ev_origin: tuple[GridJunction, Approach] = Field(
        (0, "W"), description="junction (row-major; -1: the last) and boundary arm the ambulance enters at"
    )
    ev_destination: tuple[GridJunction, Approach] = Field(
        (-1, "E"), description="junction (-1: the last) and boundary arm it leaves by"
    )

    @model_validator(mode="after")
    def _grid_rules(self) -> GridConfig:
        rows, cols = self.rows, self.cols
        _check_ratios("turn_ratios", self.turn_ratios)
        n_links = (cols - 1) + (rows - 1)
        _check_count("spacing_m", self.spacing_m, (1, n_links), f"one, or cols-1 then rows-1 for {rows} x {cols}")
        n_entries = 2 * (rows + cols)
        _check_count(
            "demand_vph", self.demand_vph, (1, n_entries), f"one, or one per boundary entry of {rows} x {cols}"
        )
        (j0, a0), (j1, a1) = self.boundary_arm("ev_origin"), self.boundary_arm("ev_destination")
        if not _reachable(rows, cols, j0, a0, j1, a1):
            _fail(
                f"config fields 'ev_origin' = {self.ev_origin!r} and 'ev_destination' = {self.ev_destination!r}: "
                f"the ambulance cannot reach that exit on a {rows} x {cols} grid (no U-turns; a single row has no "
                "block to go around); choose another ev_destination or add rows"
            )
        return self

    def boundary_arm(self, name: str) -> tuple[int, int]:
        """Return (junction, arm index) of field ``name`` (``ev_origin`` / ``ev_destination``), -1 resolved."""
        spec = getattr(self, name)
        n = self.rows * self.cols
        j, arm = spec[0] + n if spec[0] < 0 else spec[0], APPROACHES.index(spec[1])
        if not 0 <= j < n:
            _fail(
                f"config field '{name}' = {spec!r}: junction {spec[0]} is outside the {self.rows} x {self.cols} grid "
                f"(fields 'rows', 'cols'); allowed: {-n} .. {n - 1}"
            )
        r, c = divmod(j, self.cols)
        boundary = {"N": r == 0, "S": r == self.rows - 1, "W": c == 0, "E": c == self.cols - 1}
        if not boundary[spec[1]]:
            arms = [a for a in APPROACHES if boundary[a]]
            where = f"its boundary arms are {', '.join(arms)}" if arms else "it is not on the boundary"
            _fail(
                f"config field '{name}' = {spec!r} is not a boundary arm of the {self.rows} x {self.cols} grid "
                f"(fields 'rows', 'cols'): junction {j} is at row {r}, col {c}; {where}"
            )
        return j, arm


class ArterialConfig(NetworkConfig):
    """Configuration of ``EVCorridor/Arterial-v2``: an irregular arterial W-E of four-arm and T-junctions."""

    side_streets: tuple[SideStreets, ...] = Field(
        ("NS", "S", "NS", "N", "NS"),
        min_length=2,
        max_length=8,
        description="per junction W to E, its side streets: 'NS' a four-arm junction, 'N' or 'S' a T-junction",
    )
    spacing_m: tuple[Spacing, ...] = Field(
        (220.0, 340.0, 180.0, 290.0), min_length=1, description="junction spacing: one value, or one per link [m]"
    )
    arterial_lanes: tuple[LaneCount, ...] = Field(
        (3, 3, 4, 3, 2, 3),
        min_length=3,
        description="lanes per direction of each arterial road W to E: the W entry, every link, the E exit "
        "(junctions + 1 values); lane 0 is the median lane",
    )
    side_lanes: tuple[LaneCount, ...] = Field(
        (2, 2, 3, 2, 2), min_length=1, description="lanes per direction of the side streets: one, or one per junction"
    )
    junction_phases: tuple[tuple[tuple[Movement, ...], ...], ...] = Field(
        (),
        description="phase plan of every junction (empty: each junction's default plan; an empty plan in the list: "
        "that junction's default), each a list of phases of movements like 'WT'",
    )
    arterial_entry_length_m: float = Field(250.0, ge=50.0, le=2000.0, description="arterial boundary approaches [m]")
    side_entry_length_m: float = Field(150.0, ge=50.0, le=2000.0, description="side-street boundary approaches [m]")
    arterial_demand_vph: tuple[Vph3000, Vph3000] = Field((1000.0, 1000.0), description="W and E entries [veh/h]")
    side_demand_vph: tuple[Vph2000, ...] = Field(
        (250.0,), min_length=1, description="each side-street entry W to E (N before S), or one value [veh/h]"
    )
    arterial_turn_ratios: tuple[Ratio, Ratio, Ratio] = Field(
        (0.1, 0.8, 0.1), description="left, through, right; a T's missing turn's share goes to the others"
    )
    side_turn_ratios: tuple[Ratio, Ratio, Ratio] = Field(
        (0.2, 0.6, 0.2),
        description="left, through, right; a T's stem has no through: left and right share it (evenly if both are 0)",
    )
    ev_origin: Literal["W", "E"] = Field("W", description="arterial end the ambulance enters")

    @property
    def junctions(self) -> int:
        """Number of junctions (one per ``side_streets`` entry)."""
        return len(self.side_streets)

    @model_validator(mode="after")
    def _arterial_rules(self) -> ArterialConfig:
        k = self.junctions
        if self.phases:
            _fail(
                "config field 'phases' does not apply to Arterial-v2: its junctions differ; "
                "give one plan per junction in 'junction_phases'"
            )
        _check_ratios("arterial_turn_ratios", self.arterial_turn_ratios)
        _check_ratios("side_turn_ratios", self.side_turn_ratios)
        _check_count("spacing_m", self.spacing_m, (1, k - 1), f"one, or one per link with {k} junctions")
        _check_count("arterial_lanes", self.arterial_lanes, (k + 1,), f"junctions + 1 roads for {k} junctions")
        _check_count("side_lanes", self.side_lanes, (1, k), f"one, or one per junction for {k}")
        _check_count("junction_phases", self.junction_phases, (0, k), f"none, or one plan per junction for {k}")
        n_side = sum(len(s) for s in self.side_streets)
        _check_count("side_demand_vph", self.side_demand_vph, (1, n_side), f"one, or one per side entry ({n_side})")
        return self


class RoundaboutConfig(NetworkConfig):
    """Configuration of ``EVCorridor/Roundabout-v3``: a four-arm roundabout, the intersection's demand interface."""

    lanes: int = Field(1, ge=1, le=2, description="lanes of the ring, of every entry and of every exit")
    island_radius_m: float = Field(
        0.0,
        ge=0.0,
        le=60.0,
        description="central island radius where the arms meet the ring; 0: 24 m (one lane) or 28 m (two) [m]",
    )
    approach_length_m: float = Field(250.0, ge=50.0, le=2000.0, description="entry yield line to network entry [m]")
    exit_length_m: float = Field(150.0, ge=30.0, le=1000.0, description="ring to network exit [m]")
    demand_vph: tuple[Vph3000, Vph3000, Vph3000, Vph3000] = Field(
        (900.0, 600.0, 900.0, 600.0), description="demand per approach N, E, S, W [veh/h]"
    )
    turn_ratios: tuple[Ratio, Ratio, Ratio] = Field(
        (0.15, 0.70, 0.15), description="left (3/4 round), through (1/2), right (1/4); sum 1"
    )
    ev_approaches: tuple[Approach, ...] = Field(
        APPROACHES, min_length=1, description="approaches the ambulance may come from (seeded choice)"
    )
    ev_turn: Literal["L", "T", "R", "random"] = Field("T", description="ambulance turn; 'random': by turn_ratios")
    critical_headway_s: float | None = Field(
        None,
        ge=1.0,
        le=10.0,
        description="an entering driver needs this long before the next circulating vehicle reaches the entry; "
        "None: HCM 6th ed.'s, from its entry capacity model's coefficients: 4.98 (one lane), 4.54 (two-lane "
        "entry, one circulating lane) [s]",
    )

    @model_validator(mode="after")
    def _roundabout_rules(self) -> RoundaboutConfig:
        _check_ratios("turn_ratios", self.turn_ratios)
        if self.phases:
            _fail("config field 'phases' does not apply to Roundabout-v3: a roundabout has no signals")
        if 0.0 < self.island_radius_m < self.smallest_island_m:
            _fail(
                f"config field 'island_radius_m' = {self.island_radius_m}: a {self.lanes}-lane ring needs at least "
                f"{self.smallest_island_m} m (or 0 for the default)"
            )
        return self

    @property
    def smallest_island_m(self) -> float:
        """Return the smallest island radius whose ring arcs are long enough for ``lanes`` [m]."""
        return 24.0 if self.lanes == 1 else 28.0

    @property
    def ring_radius_m(self) -> float:
        """Return the central island radius at the arms [m] (``island_radius_m``, 0: the smallest for ``lanes``)."""
        return self.island_radius_m or self.smallest_island_m


RESCO_WINDOW_S = 3600.0  # every RESCO scenario's window: one hour [s]


def played_window_s(demand_scale: float) -> float:
    """Return how long RESCO's window lasts played ``demand_scale`` times faster [s]: where its demand ends."""
    return RESCO_WINDOW_S / demand_scale


_RESCO_FIXED = ("spacing_m", "exit_length_m", "phases", "turn_lateral_accel_mps2", "demand_profile")


class RescoConfig(NetworkConfig):
    """Fields of the ``EVCorridor/RESCO-<scenario>-v0`` envs: a RESCO scenario's network, programs and demand from
    sumo-rl's files; each scenario's config (below) sets its speed limit and ambulance trip."""

    horizon_s: float = Field(
        3480.0,
        ge=10.0,
        le=RESCO_WINDOW_S,
        description="decisions, one simulated second apart; default: the rest of RESCO's hour after the warm-up [s]",
    )
    window_offset_s: float = Field(
        0.0,
        ge=0.0,
        le=RESCO_WINDOW_S - 10.0,
        description="where in RESCO's window the episode (its warm-up first) "
        "starts, in the episode's clock (at demand_scale 2, 600 s is 20 min into the route file's hour) [s]",
    )
    demand_scale: float = Field(
        1.0,
        ge=0.25,
        le=3.0,
        description="the route file's departures played this many times faster: this many "
        "times its flow, the same routes (2: its hour in 30 min)",
    )
    ev_from_edge: str = Field("", description="SUMO edge the ambulance enters by (on a boundary road, inbound)")
    ev_to_edge: str = Field("", description="SUMO edge it leaves by (on a boundary road, outbound)")

    @model_validator(mode="after")
    def _resco_rules(self) -> RescoConfig:
        fixed = sorted(set(_RESCO_FIXED) & self.model_fields_set)
        if fixed:
            _fail(
                f"config field(s) {', '.join(repr(k) for k in fixed)} do not apply to a RESCO scenario: its network "
                "file sets the geometry, signal programs and turn speeds, its route file the demand"
            )
        end = self.window_offset_s + self.warmup_s + self.horizon_s
        if end > played_window_s(self.demand_scale):
            _fail(
                f"config fields 'window_offset_s' + 'warmup_s' + 'horizon_s' = {end:g}: the episode must fit in "
                f"RESCO's {RESCO_WINDOW_S:g} s window played {self.demand_scale:g} times faster ('demand_scale'), "
                f"{played_window_s(self.demand_scale):g} s: the route file's demand ends there"
            )
        return self


_RESCO_SPEED = (
    "the network's top speed limit, default the fastest in its file; every road keeps its own share of it from the "
    "file [m/s]"
)


class Cologne1Config(RescoConfig):
    """Configuration of ``EVCorridor/RESCO-cologne1-v0``: one signalized junction of Cologne, 7:00-8:00."""

    speed_limit_mps: float = Field(19.44, ge=3.0, le=35.0, description=_RESCO_SPEED)
    ev_from_edge: str = Field("-32038056#3", description="SUMO edge the ambulance enters by")
    ev_to_edge: str = Field("-28198821#4", description="SUMO edge it leaves by")


class Cologne3Config(RescoConfig):
    """Configuration of ``EVCorridor/RESCO-cologne3-v0``: three signals of a Cologne arterial and the priority
    junctions between them, 7:00-8:00."""

    speed_limit_mps: float = Field(13.89, ge=3.0, le=35.0, description=_RESCO_SPEED)
    ev_from_edge: str = Field("319261593#12", description="SUMO edge the ambulance enters by")
    ev_to_edge: str = Field("241660955#17", description="SUMO edge it leaves by")


class Cologne8Config(RescoConfig):
    """Configuration of ``EVCorridor/RESCO-cologne8-v0``: eight signals of Cologne and the priority and
    right-before-left junctions between them, 7:00-8:00."""

    speed_limit_mps: float = Field(13.89, ge=3.0, le=35.0, description=_RESCO_SPEED)
    ev_from_edge: str = Field("-4936412", description="SUMO edge the ambulance enters by")
    ev_to_edge: str = Field("28675510#7", description="SUMO edge it leaves by")


class Ingolstadt1Config(RescoConfig):
    """Configuration of ``EVCorridor/RESCO-ingolstadt1-v0``: one signalized junction of Ingolstadt, 16:00-17:00."""

    speed_limit_mps: float = Field(13.89, ge=3.0, le=35.0, description=_RESCO_SPEED)
    ev_from_edge: str = Field("104010354", description="SUMO edge the ambulance enters by")
    ev_to_edge: str = Field("124812857#0", description="SUMO edge it leaves by")


class Ingolstadt7Config(RescoConfig):
    """Configuration of ``EVCorridor/RESCO-ingolstadt7-v0``: seven signals of an Ingolstadt arterial and the
    priority junctions between them, 16:00-17:00."""

    speed_limit_mps: float = Field(13.89, ge=3.0, le=35.0, description=_RESCO_SPEED)
    ev_from_edge: str = Field("124812856#0", description="SUMO edge the ambulance enters by")
    ev_to_edge: str = Field("-266565295#5", description="SUMO edge it leaves by")


class Ingolstadt21Config(RescoConfig):
    """Configuration of ``EVCorridor/RESCO-ingolstadt21-v0``: 21 signals of Ingolstadt (ingolstadt7's arterial among
    them) and the priority junctions between them, 16:00-17:00."""

    speed_limit_mps: float = Field(27.78, ge=3.0, le=35.0, description=_RESCO_SPEED)
    ev_from_edge: str = Field("124812856#0", description="SUMO edge the ambulance enters by")
    ev_to_edge: str = Field("306240162#0", description="SUMO edge it leaves by")


class Grid4x4Config(RescoConfig):
    """Configuration of ``EVCorridor/RESCO-grid4x4-v0``: RESCO's synthetic 4 x 4 grid, its first hour."""

    speed_limit_mps: float = Field(13.89, ge=3.0, le=35.0, description=_RESCO_SPEED)
    ev_from_edge: str = Field("bottom0A0", description="SUMO edge the ambulance enters by")
    ev_to_edge: str = Field("D3right3", description="SUMO edge it leaves by")


class Arterial4x4Config(RescoConfig):
    """Configuration of ``EVCorridor/RESCO-arterial4x4-v0``: RESCO's synthetic arterial grid, its first hour
    (oversaturated, in SUMO too)."""

    speed_limit_mps: float = Field(20.0, ge=3.0, le=35.0, description=_RESCO_SPEED)
    ev_from_edge: str = Field("np1_nt1", description="SUMO edge the ambulance enters by")
    ev_to_edge: str = Field("nt16_np8", description="SUMO edge it leaves by")


def _reachable(rows: int, cols: int, j0: int, arm0: int, j1: int, arm1: int) -> bool:
    """Return whether a vehicle entering junction ``j0`` by boundary arm ``arm0`` can leave ``j1`` by ``arm1``.

    Breadth-first over (junction, heading) with left, through and right turns (no U-turns).
    """
    steps = {0: (-1, 0), 1: (0, 1), 2: (1, 0), 3: (0, -1)}  # arm / heading index -> (row, col) step
    start = (j0, (arm0 + 2) % 4)  # entering by the W arm means heading E
    seen, todo = {start}, [start]
    while todo:
        j, heading = todo.pop()
        for out in (heading, (heading + 3) % 4, (heading + 1) % 4):  # through, left, right
            r, c = divmod(j, cols)
            dr, dc = steps[out]
            if not (0 <= r + dr < rows and 0 <= c + dc < cols):
                if (j, out) == (j1, arm1):
                    return True
                continue
            state = ((r + dr) * cols + c + dc, out)
            if state not in seen:
                seen.add(state)
                todo.append(state)
    return False


def with_v1_reward(config_class: type[C]) -> type[C]:
    """Return ``config_class`` with the v1 default reward weights (:data:`V1_REWARD_WEIGHTS`): the config of
    the env's ``-v1`` id, whose dynamics, observations and metrics are its ``-v2``'s."""
    return type(  # type: ignore[return-value]
        f"{config_class.__name__}V1",
        (config_class,),
        {
            "__module__": config_class.__module__,
            "__doc__": f"{config_class.__doc__}\n\nThe -v1 id: the v1 default reward weights.",
            "__annotations__": {"reward_weights": RewardWeightsV1},
            "reward_weights": Field(V1_REWARD_WEIGHTS, description="weights of the reward components"),
        },
    )


def json_schema(env: str | type) -> dict[str, Any]:
    """Return the JSON Schema (draft 2020-12) of an env's config; ``env`` is an env id, env class or config class."""
    if isinstance(env, str):
        from evcorridor.envs.registration import env_class  # lazy: the envs import this module

        env = env_class(env)
    config_class = getattr(env, "config_class", env)
    if not (isinstance(config_class, type) and issubclass(config_class, ConfigBase)):
        raise ConfigError(f"expected an env id, an env class or a config class, got {_show(env)}")
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **config_class.model_json_schema()}


__all__ = [
    "APPROACHES",
    "DEMAND_PROFILES",
    "SENSING_PRESET_NAMES",
    "TURNS",
    "V1_REWARD_WEIGHTS",
    "WEATHER",
    "Arterial4x4Config",
    "ArterialConfig",
    "Cologne1Config",
    "Cologne3Config",
    "Cologne8Config",
    "ConfigBase",
    "ConfigError",
    "CorridorConfig",
    "Grid4x4Config",
    "GridConfig",
    "Ingolstadt1Config",
    "Ingolstadt21Config",
    "Ingolstadt7Config",
    "IntersectionConfig",
    "LatticeConfig",
    "NetworkConfig",
    "RescoConfig",
    "RewardWeights",
    "TrafficConfig",
    "default_entry_window",
    "json_schema",
]
