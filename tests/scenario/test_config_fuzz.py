"""Config fuzz: cases generated from each env config's JSON Schema, for every field.

Bad values (NaN, infinities, out of range, huge, wrong type, a list for a scalar, a
scalar for a tuple, wrong lengths, strings for bools, cross-field conflicts) must raise
a ConfigError naming the field. Valid values (boundaries, ints for floats, numpy scalars
and arrays) must be accepted, be stored as plain Python data equal to the Python value,
and build the env. The default run builds envs from valid values packed several fields
to a config; the slow run (``-m slow``, in CI) builds one env per valid value.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import evcorridor
from evcorridor.envs.registration import env_class
from evcorridor.scenario.config import ConfigError, json_schema

CONFIGS = {env_id: env_class(env_id).config_class for env_id in evcorridor.ENV_IDS}
ARTERIAL = "EVCorridor/Arterial-v2"
ROUNDABOUT = "EVCorridor/Roundabout-v3"
PLAIN_TYPES = (bool, int, float, str, tuple, dict, type(None))
# Valid boundary values of some fields need other fields set (cross-field rules).
CONTEXT: dict[str, dict[str, Any]] = {
    "min_green_s": {"max_green_s": 180.0},
    "ev_entry_time_s": {"horizon_s": 36000.0},
    "ev_incident_segment": {"junctions": 8},
    "ev_origin": {"rows": 5, "cols": 5},
    "ev_destination": {"rows": 5, "cols": 5},
    "pedestrian_interval": {"pedestrian_phases": True},
}
VALID_EXTRA: dict[str, list[Any]] = {
    "phases": [
        (("NT", "ST", "NR", "SR"), ("ET", "WT", "ER", "WR")),
        [["NL", "SL"], ["EL", "WL"], ["NT", "ST"]],
        np.array([["NT", "ST"], ["ET", "WT"]]),
    ],
    "ev_approaches": [("N",), ["S", "W"], np.array(["E"]), (np.str_("W"),)],
    "ev_origin": [(np.int64(0), np.str_("W")), [0, "N"], np.array([0, "W"], dtype=object), (-25, "W"), (24, "E")],
    "ev_destination": [(np.int32(-1), "S"), [4, "E"], (20, "S")],
    "arm_headings_deg": [(330.0, 60.0, 160.0, 250.0), [20, 90, 200, 270], np.array([0.0, 100.0, 180.0, 280.0])],
}
BAD_EXTRA: dict[str, list[Any]] = {
    "phases": ["NT", ("NT",), (("NX",),), ((1,),), 5, (("NT",), "ST")],
    "ev_approaches": ["NS", ("X",), ()],
    "ev_origin": [(0, "E"), (9, "W"), (4, "N"), (0.0, "W"), (True, "W"), "0W", (0, "W", 1)],
    "ev_destination": [(4, "E"), (0, "E"), (-10, "E")],
}


@dataclass(frozen=True)
class Case:
    """One fuzz input: ``value`` at field ``path`` (dotted for nested fields) of ``env_id``'s config."""

    env_id: str
    path: str
    value: Any
    valid: bool
    context: dict[str, Any] = field(default_factory=dict)
    names: tuple[str, ...] = ()  # fields the message must name (default: the field itself)

    def config(self) -> dict[str, Any]:
        """Return the config mapping of this case."""
        *parents, leaf = self.path.split(".")
        cfg: dict[str, Any] = {}
        node = cfg
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = self.value
        fields = CONFIGS[self.env_id].field_names()
        return {**{k: v for k, v in self.context.items() if k in fields}, **cfg}

    @property
    def id(self) -> str:
        return f"{self.env_id.split('/')[1]}-{self.path}-{_label(self.value)}"


def _label(value: Any) -> str:
    text = f"{type(value).__name__}:{value!r}".replace("\n", "")
    return text if len(text) < 40 else text[:37] + "..."


def _resolve(schema: dict[str, Any], defs: dict[str, Any]) -> dict[str, Any]:
    return defs[schema["$ref"].split("/")[-1]] if "$ref" in schema else schema


def _fields(env_id: str) -> Iterator[tuple[str, dict[str, Any], dict[str, Any]]]:
    """Yield (dotted path, schema, defs) for every field, nested fields included."""
    schema = json_schema(env_id)
    defs = schema.get("$defs", {})

    def walk(props: dict[str, Any], prefix: str) -> Iterator[tuple[str, dict[str, Any], dict[str, Any]]]:
        for name, sub in props.items():
            sub = {**_resolve(sub, defs), **{k: v for k, v in sub.items() if k != "$ref"}}
            yield prefix + name, sub, defs
            if sub.get("type") == "object":
                yield from walk(sub["properties"], prefix + name + ".")

    yield from walk(schema["properties"], "")


def _numbers(s: dict[str, Any], name: str) -> tuple[list[Any], list[Any]]:
    """Return (valid, bad) values for a number or integer schema."""
    lo, hi, integer = s["minimum"], s["maximum"], s["type"] == "integer"
    default = s.get("default", lo)
    valid: list[Any] = [lo, hi, default]
    bad: list[Any] = [math.nan, math.inf, -math.inf, np.float64(math.nan), 1e300, -1e300, 10**400, -(10**400)]
    bad += ["1", "abc", None, {}, [default], (default,), np.array([default]), True, False, 1j]
    bad += [lo - max(1, abs(lo)), hi + max(1, abs(hi))]
    if lo >= 0:
        bad.append(-0.5 if not integer else -1)
    if integer:
        valid += [np.int64(lo), np.int32(hi), np.uint8(default) if default >= 0 else np.int8(default)]
        halves = [lo + 0.5, np.float64(lo + 0.5)]
        # integral floats: refused for counts, accepted for the frequency (documented rule)
        (valid if name == "simulation_frequency_hz" else bad).extend([float(default), np.float32(default)])
        bad += halves + [np.float64(math.inf)]
    else:
        valid += [np.float64(lo), np.float32(hi), np.float32(default), np.array(default)]
        valid += [int(v) for v in (lo, hi) if float(v).is_integer()] + [np.int64(int(hi))]
    return valid, bad


def _element_values(item: dict[str, Any]) -> tuple[Any, list[Any]]:
    """Return (a valid element, bad elements) for an array item schema."""
    if "enum" in item:
        return item["enum"][0], ["ZZ", None, 1]
    if item.get("type") == "array":
        return (), ["NT", 1]
    lo, hi = item["minimum"], item["maximum"]
    bad: list[Any] = [math.nan, math.inf, hi + max(1, abs(hi)), lo - max(1, abs(lo)), "1", None]
    if item["type"] == "integer":
        bad += [lo + 0.5, True]
    return lo, bad


def _arrays(s: dict[str, Any], name: str) -> tuple[list[Any], list[Any]]:
    """Return (valid, bad) values for an array schema (fixed or variable length)."""
    default = tuple(s["default"])
    n_min, n_max = s.get("minItems", 0), s.get("maxItems")
    items = s.get("prefixItems") or [s["items"]] * max(len(default), 1)
    valid: list[Any] = [list(default)] if default else [[]]
    bad: list[Any] = [None, {}, "x", 3]
    if default and not isinstance(default[0], (str, list)):
        scalars = isinstance(default[0], (int, float)) and not isinstance(default[0], bool)
        bad.append(default[0])  # a scalar for a tuple
        if scalars and "prefixItems" not in s or all(i == items[0] for i in items):
            valid.append(np.array(default))
            floats = [tuple(np.float32(v) for v in default), tuple(np.float64(v) for v in default)]
            # integral floats: refused for counts (the documented rule), accepted for real-valued items
            (bad if items[0].get("type") == "integer" else valid).extend(floats)
            if items[0].get("type") == "integer":
                valid.append(tuple(np.int64(v) for v in default))
            lo, hi = items[0].get("minimum"), items[0].get("maximum")
            # (bearings all equal are no junction; turn ratios must sum to 1; entry times are a window)
            if (
                lo is not None
                and not name.endswith("turn_ratios")
                and name not in ("ev_entry_time_s", "arm_headings_deg")
            ):
                valid += [(lo,) * len(default), (hi,) * len(default)]
            if name == "ev_entry_time_s":
                valid += [(lo, lo), (lo, hi), (hi, hi)]
            if name.endswith("turn_ratios"):
                valid += [(0, 1, 0), (1.0, 0.0, 0.0), np.array([0.0, 0.0, 1.0])]
    if n_max is not None and n_max == n_min:
        bad += [default[:-1], default + default[-1:]]
    elif n_min:
        bad.append(())
    for i, item in enumerate(items[: len(default)]):
        _, bad_elements = _element_values(item)
        for b in bad_elements:
            bad.append(default[:i] + (b,) + default[i + 1 :])
    return valid, bad


def _cases_for(env_id: str) -> Iterator[Case]:
    for path, s, _defs in _fields(env_id):
        name = path.split(".")[-1]
        # an optional field (a value or None): the value's cases, None valid
        nullable = "anyOf" in s and {"type": "null"} in s["anyOf"]
        if nullable:
            (inner,) = [o for o in s["anyOf"] if o != {"type": "null"}]
            s = {**inner, "default": inner.get("minimum")}
        kind = s.get("type")
        if "enum" in s:
            valid = [*s["enum"], np.str_(s["enum"][-1])]
            bad = ["nope", "", None, 1, True, [s["enum"][0]], s["enum"][0].upper() + "_"]
        elif kind in ("number", "integer"):
            valid, bad = _numbers(s, name)
        elif kind == "boolean":
            valid = [True, False, np.bool_(True), np.bool_(False)]
            bad = ["False", "True", "no", "yes", "", 0, 1, 1.0, np.int64(1), None, [True], np.array([True])]
        elif kind == "array":
            valid, bad = _arrays(s, name)
        elif kind == "object":
            valid = [{}, dict(s["default"])]
            bad = [3, "x", None, [1.0], {"bogus": 1.0}]
        else:  # pragma: no cover - a new kind of field needs cases here
            raise AssertionError(f"no fuzz cases for {path}: {s}")
        if name == "phases" and env_id in (ARTERIAL, ROUNDABOUT):  # one plan per junction instead / no signals
            bad += VALID_EXTRA["phases"]
        elif kind == "array" or name not in ("ev_origin", "ev_destination"):  # Corridor's ev_origin is a choice
            valid += VALID_EXTRA.get(name, [])
            bad += BAD_EXTRA.get(name, [])
        if nullable:
            valid, bad = [*valid, None], [b for b in bad if b is not None]
        ctx = CONTEXT.get(name, {})
        yield from (Case(env_id, path, v, True, ctx) for v in valid)
        yield from (Case(env_id, path, b, False) for b in bad)


def _cross_field_cases() -> Iterator[Case]:
    """Values each fine alone but inconsistent with another field: the message names both."""
    i, c, g, a, r = evcorridor.ENV_IDS
    both = ("ev_entry_time_s", "horizon_s")
    yield Case(i, "ev_entry_time_s", (0.0, 400.0), False, names=both)
    yield Case(c, "ev_entry_time_s", (30.0, 90.0), False, {"horizon_s": 60.0}, names=both)
    yield Case(c, "max_green_s", 10.0, False, {"min_green_s": 20.0}, names=("max_green_s", "min_green_s"))
    yield Case(c, "ev_incident_segment", 5, False, names=("ev_incident_segment", "junctions"))
    yield Case(c, "spacing_m", (200.0, 200.0), False)
    yield Case(c, "side_demand_vph", (1.0, 2.0, 3.0), False)
    yield Case(g, "demand_vph", (1.0, 2.0), False)
    yield Case(g, "spacing_m", (200.0, 200.0, 200.0), False)
    yield Case(g, "ev_destination", (0, "S"), False, {"rows": 2}, names=("ev_destination", "rows"))
    trip = ("ev_origin", "ev_destination")
    yield Case(g, "ev_destination", (0, "W"), False, {"rows": 1, "cols": 2}, names=trip)  # would need a U-turn
    yield Case(r, "phases", (("NT",),), False)  # a roundabout has no signals
    for env_id, name in ((i, "turn_ratios"), (c, "side_turn_ratios"), (g, "turn_ratios"), (r, "turn_ratios")):
        yield Case(env_id, name, (0.5, 0.5, 0.5), False)
    yield Case(c, "parking_zone_m", 20.0, False)
    yield Case(c, "pedestrian_interval", "exclusive", False)  # (without pedestrian phases)
    yield Case(c, "ev_detection_precision", 0.05, False)
    yield Case(g, "ev_detection_recall", -0.5, False)
    yield Case(i, "ev_entry_time_s", (90.0, 30.0), False)
    yield Case(i, "simulation_frequency_hz", 1.5, False)
    yield Case(i, "arm_headings_deg", (0.0, 0.0, 0.0, 0.0), False)  # each bearing fine, together no junction
    yield Case(i, "arm_headings_deg", (0.0, 20.0, 180.0, 270.0), False)  # a left turn bending 160 degrees
    # Arterial-v2: counts follow the number of junctions (side_streets)
    yield Case(a, "arterial_lanes", (3, 3, 3), False, names=("arterial_lanes",))
    yield Case(a, "side_lanes", (2, 2), False)
    yield Case(a, "spacing_m", (200.0, 200.0), False)
    yield Case(a, "side_demand_vph", (1.0, 2.0), False)
    yield Case(a, "junction_phases", ((("WT", "ET"),),), False)


ALL_CASES = [case for env_id in evcorridor.ENV_IDS for case in _cases_for(env_id)] + list(_cross_field_cases())
BAD = [case for case in ALL_CASES if not case.valid]
VALID = [case for case in ALL_CASES if case.valid]


def test_cases_cover_every_field() -> None:
    for env_id in evcorridor.ENV_IDS:
        paths = {path for path, *_ in _fields(env_id)}
        assert paths == {c.path for c in ALL_CASES if c.env_id == env_id and c.valid}
        assert paths == {c.path for c in ALL_CASES if c.env_id == env_id and not c.valid}
    assert len(ALL_CASES) > 1500


def test_every_bad_value_is_a_clear_config_error() -> None:
    unclear, accepted = [], []
    for case in BAD:
        try:
            CONFIGS[case.env_id].from_dict(case.config())
        except ConfigError as err:
            msg = str(err)
            names = case.names or (case.path,)
            if not all(name in msg for name in names) or "config field" not in msg and "config key" not in msg:
                unclear.append((case.id, msg))
        except Exception as err:  # noqa: BLE001 - any other exception is a failure of this test
            unclear.append((case.id, f"{type(err).__name__}: {err}"))
        else:
            accepted.append(case.id)
    assert not accepted, f"{len(accepted)} bad values accepted: {accepted[:20]}"
    assert not unclear, f"{len(unclear)} unclear errors: {unclear[:20]}"


def _plain(value: Any) -> bool:
    """Return whether ``value`` is plain Python data all the way down (no numpy)."""
    if isinstance(value, tuple):
        return all(_plain(v) for v in value)
    if isinstance(value, dict):
        return all(_plain(v) for v in value.values())
    return isinstance(value, PLAIN_TYPES)


def _python(value: Any) -> Any:
    """Return ``value`` as the Python value a user would write (numpy converted by hand)."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return tuple(_python(v) for v in value)
    return value


def test_every_valid_value_is_accepted_as_plain_python() -> None:
    rejected, wrong = [], []
    for case in VALID:
        cls = CONFIGS[case.env_id]
        try:
            cfg = cls.from_dict(case.config())
        except ConfigError as err:
            rejected.append((case.id, str(err)))
            continue
        top = case.path.split(".")[0]
        if not _plain(cfg.to_dict()[top]) or not _plain(getattr(cfg, top).__dict__ if "." in case.path else ()):
            wrong.append((case.id, "not plain Python"))
        python = Case(case.env_id, case.path, _python(case.value), True, case.context)
        if cfg != cls.from_dict(python.config()):
            wrong.append((case.id, "differs from the same value given as Python data"))
        hash(cfg)  # frozen and hashable
    assert not rejected, f"{len(rejected)} valid values rejected: {rejected[:20]}"
    assert not wrong, wrong[:20]


def _merge(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """Return ``a`` updated by ``b``, nested mappings merged."""
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _packed(cases: list[Case]) -> list[dict[str, Any]]:
    """Return configs merging valid cases of different fields, as long as they stay valid together."""
    packs: list[tuple[dict[str, Any], set[str]]] = []
    cls = CONFIGS[cases[0].env_id]
    for case in cases:
        paths = {case.path, *case.context}
        for i, (cfg, used) in enumerate(packs):
            if paths & used:
                continue
            merged = _merge(cfg, case.config())
            try:
                cls.from_dict(merged)
            except ConfigError:
                continue
            packs[i] = (merged, used | paths)
            break
        else:
            packs.append((case.config(), paths))
    return [cfg for cfg, _ in packs]


# the two largest networks take 8-12 s each: they run with the slow tests
BUILD_SLOW = ("EVCorridor/Grid-v2", "EVCorridor/Arterial-v2")


@pytest.mark.parametrize(
    "env_id", [pytest.param(e, marks=pytest.mark.slow) if e in BUILD_SLOW else e for e in evcorridor.ENV_IDS]
)
def test_valid_values_build_the_env(env_id: str) -> None:
    for cfg in _packed([c for c in VALID if c.env_id == env_id]):
        gym.make(env_id, config=cfg).close()


def test_bad_values_are_refused_by_make() -> None:
    # the env applies its config through the same validation; one bad value per field suffices here
    first = {(c.env_id, c.path): c for c in reversed(BAD)}
    for case in first.values():
        with pytest.raises(ConfigError) as err:
            gym.make(case.env_id, config=case.config())
        assert all(name in str(err.value) for name in case.names or (case.path,)), case.id


@pytest.mark.slow
@pytest.mark.parametrize("env_id", evcorridor.ENV_IDS)
def test_each_valid_value_builds_the_env(env_id: str) -> None:
    failures = []
    for case in (c for c in VALID if c.env_id == env_id):
        try:
            gym.make(case.env_id, config=case.config()).close()
        except Exception as err:  # noqa: BLE001 - collected and reported together
            failures.append((case.id, f"{type(err).__name__}: {err}"))
    assert not failures, failures[:20]


@pytest.mark.slow
def test_each_bad_value_is_refused_by_make() -> None:
    for case in BAD:
        with pytest.raises(ConfigError) as err:
            gym.make(case.env_id, config=case.config())
        assert all(name in str(err.value) for name in case.names or (case.path,)), case.id
