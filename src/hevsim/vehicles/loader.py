"""Loading a vehicle: the JSON file, validated by the schema of its ``powertrain.kind``, then
its tables, into the parameter vector and maps the time loop takes. A file once loaded is kept
(by path and file stamp: modification time, size, inode), so loading it again by name costs nothing."""

from __future__ import annotations

import difflib
import json
import os
from dataclasses import dataclass
from functools import cache, cached_property
from importlib import resources
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from ..errors import ARGUMENT, InputError, bare_name_hint, check_path_name, expectation, text_of
from ..file_stamp import file_stamp
from . import tables
from .schema import SPECS, ConstantVoltageBattery, VehicleBase

SHIPPED = resources.files("hevsim.vehicles")
# EPA test-cell temperature: 68-86 °F (40 CFR 86.130); hevsim's default is its middle, 77 °F.
DEFAULT_AMBIENT_C = 25.0
SHIPPED_DATA = SHIPPED / "data"


@dataclass(frozen=True, eq=False)
class Vehicle:
    """A validated vehicle, ready to simulate."""

    spec: VehicleBase
    parameters: np.ndarray      # indexed by its topology's P
    maps: tuple                 # its topology's Maps
    source: str

    @cached_property
    def name(self) -> str:
        """The file's ``name``; but a copy of a shipped vehicle, edited or not, is named by its
        own file (``my_insight``), or by its path where the file bears a shipped name too
        (``copies/insight2000.json``): results must never pass it off as the shipped car. (Found
        once: it resolves paths, which would cost every run a quarter of a millisecond.)"""
        shipped = list_vehicles()
        if self.spec.name in shipped and not is_shipped(self.source):
            stem = Path(self.source).stem
            return text_of(stem if stem not in shipped else self.source)
        return self.spec.name

    @property
    def kind(self) -> str:
        return self.spec.powertrain.kind

    @property
    def strategy(self) -> str:
        """The name of its strategy (``none`` for a vehicle that leaves nothing to choose)."""
        control = getattr(self.spec, "control", None)
        return "none" if control is None else control.strategy

    @cached_property
    def peak_brake_efficiency(self) -> float:
        """The best brake efficiency of the engine's own tables: T·ω/(ṁ·LHV) over the fuel
        map's nodes with T > 0 and ṁ > 0, or the maximum of an efficiency-against-power curve."""
        engine, maps = self.spec.engine, self.maps
        if getattr(engine, "model", "fuel_map") == "efficiency_curve":
            return float(np.max(maps.power_efficiency))
        efficiency = tables.node_brake_efficiency(maps.fuel_speed_rad_s[0], maps.fuel_torque_nm[0], maps.fuel_rate_g_s,
                                                  engine.fuel_lhv_j_per_g)
        return float(np.max(efficiency[np.isfinite(efficiency)]))

    def with_parameters(self, parameters: np.ndarray) -> Vehicle:
        return Vehicle(self.spec, parameters, self.maps, self.source)


@cache
def shipped_names() -> tuple[str, ...]:
    return tuple(sorted(p.name.removesuffix(".json") for p in SHIPPED.iterdir() if p.name.endswith(".json")))


def list_vehicles() -> list[str]:
    return list(shipped_names())


def is_shipped(source: str) -> bool:
    """Whether ``source`` is one of hevsim's own vehicle files."""
    try:
        return Path(source).resolve().parent == Path(str(SHIPPED)).resolve()
    except OSError:
        return False


# absolute path -> (file stamps of the file and of every table it read, Vehicle): a vehicle is
# immutable, so one object serves every caller until one of its files changes. (Keyed by the
# absolute path, not the resolved one: resolving walks every directory of the path, a tenth of a
# millisecond of every run by name; two spellings of one file are then two entries, each checked.)
_LOADED: dict[str, tuple[tuple[tuple[str, tuple[int, int, int]], ...], Vehicle]] = {}


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    """A shipped vehicle by name (see ``list_vehicles``) or a vehicle JSON file by path."""
    path = resolve_vehicle_path(name_or_path)
    key = os.path.abspath(path)
    cached = _LOADED.get(key)
    if cached is None or cached[0] != stamps(path for path, _ in cached[0]):
        tables_read: list[Path] = []
        vehicle = read_vehicle(path, tables_read)
        cached = stamps([str(path), *map(str, tables_read)]), vehicle
        _LOADED[key] = cached
    return cached[1]


def tables_of(name_or_path: str | Path) -> list[Path]:
    """The table files a vehicle is built from (loading it if it is not yet)."""
    load_vehicle(name_or_path)
    return [Path(path) for path, _ in _LOADED[os.path.abspath(resolve_vehicle_path(name_or_path))][0][1:]]


def stamps(paths) -> tuple[tuple[str, tuple[int, int, int]], ...]:
    """(path, ``file_stamp``) of each file; (-1, -1, -1) for one that is gone."""
    def stamp(path: str) -> tuple[int, int, int]:
        try:
            return file_stamp(path)
        except OSError:
            return -1, -1, -1

    return tuple((path, stamp(path)) for path in paths)


class DuplicateKey(ValueError):
    """A key given twice in one JSON object: which of its values was meant cannot be told."""


def unique_keys(pairs: list[tuple[str, object]]) -> dict:
    """A JSON object's keys and values, each key once (``json``'s own parser keeps the last)."""
    keys = {}
    for key, value in pairs:
        if key in keys:
            raise DuplicateKey(key)
        keys[key] = value
    return keys


def read_vehicle(path: Path, tables_read: list[Path]) -> Vehicle:
    """The vehicle of this file, built; the table files it read are appended to ``tables_read``."""
    try:  # -sig: editors on Windows add a BOM
        raw = json.loads(Path(path).read_text(encoding="utf-8-sig"), object_pairs_hook=unique_keys)
    except json.JSONDecodeError as error:
        raise InputError(path, f"line {error.lineno}", f"valid JSON ({error.msg})") from None
    except DuplicateKey as error:
        raise InputError(path, str(error), "each key once in its object (this one is given twice)") from None
    except UnicodeDecodeError:  # a ValueError too: before the next clause
        raise InputError(path, "file", "a JSON file in UTF-8 text (saved as UTF-16, or in a legacy code page?)") \
            from None
    except ValueError:  # an integer of thousands of digits, past Python's limit for converting one
        raise InputError(path, "a number", "numbers of a few digits, not thousands") from None
    except RecursionError:
        raise InputError(path, "(top level)", "a vehicle file nested a few levels deep, not thousands") from None
    except OSError as error:
        raise InputError(path, "file", f"a readable JSON file ({error.__class__.__name__})") from None
    broken = not_text(raw)
    if broken is not None:
        raise InputError(path, broken, "text (a \\ud800-\\udfff escape alone stands for no character)")
    spec_type = spec_for_kind(path, raw)
    try:
        spec = spec_type.model_validate(raw)
    except ValidationError as error:
        raise schema_error(path, raw, error) from None
    return build(spec, Path(path).parent, str(path), tables_read)


def not_text(raw: object, at: str = "") -> str | None:
    """The dotted key of the first string (or key) of a parsed JSON file that no file or terminal
    can hold: an unpaired surrogate from a \\udXXX escape, which ``json`` lets through (in the
    key named, written as its escape). None if there is none."""
    if isinstance(raw, str):
        try:
            raw.encode("utf-8")
        except UnicodeEncodeError:
            return at or "(top level)"
        return None
    items = raw.items() if isinstance(raw, dict) else enumerate(raw) if isinstance(raw, list) else ()
    for key, value in items:
        shown = str(key).encode("utf-8", "backslashreplace").decode("utf-8")
        where = f"{at}.{shown}" if at else shown
        broken = not_text(key, where) if isinstance(key, str) else None
        broken = broken or not_text(value, where)
        if broken is not None:
            return broken
    return None


def spec_for_kind(path: Path, raw: object) -> type[VehicleBase]:
    """The schema of the file's ``powertrain.kind``: each kind has its own components."""
    kinds = ", ".join(SPECS)
    if not isinstance(raw, dict):
        raise InputError(path, "(top level)", "a JSON object with the vehicle's keys")
    powertrain = raw.get("powertrain")
    if not isinstance(powertrain, dict) or "kind" not in powertrain:
        raise InputError(path, "powertrain.kind", f"this key (it is required): one of {kinds}")
    kind = powertrain["kind"]
    if not isinstance(kind, str) or kind not in SPECS:
        raise InputError(path, "powertrain.kind", f"one of {kinds}", kind)
    return SPECS[kind]


def resolve_vehicle_path(name_or_path: str | Path) -> Path:
    if not isinstance(name_or_path, str | os.PathLike):
        raise InputError(ARGUMENT, "vehicle", "a Vehicle, a shipped vehicle's name or the path of a vehicle JSON file",
                         type(name_or_path).__name__)
    text = str(name_or_path)
    if isinstance(name_or_path, os.PathLike) or "/" in text or "\\" in text or text.endswith(".json"):
        path = Path(name_or_path)
        check_path_name(path)
        if not path.is_file():
            raise InputError(path, "file", "an existing vehicle JSON file")
        return path
    name = text.strip().lower()  # as for cycles: Insight2000 is insight2000
    if not name:  # as for cycles: a blank name is the argument's, not a name to begin the error with
        raise InputError(ARGUMENT, "vehicle", f"a shipped vehicle's name (one of {', '.join(list_vehicles())}) or the "
                         "path of a vehicle JSON file", text)
    if name not in list_vehicles():
        raise InputError(text, "vehicle", f"one of {', '.join(list_vehicles())} or a path to a vehicle JSON file"
                         + bare_name_hint(text, ".json"))
    return shipped_path(name)


@cache
def shipped_path(name: str) -> Path:
    return Path(str(SHIPPED / f"{name}.json"))


def schema_error(path: Path, raw: object, error: ValidationError) -> InputError:
    """The first schema violation as one line: the dotted key, what was expected, the value.
    A misspelt key is reported before the missing key it was meant to be."""
    first = sorted(error.errors(), key=lambda e: e["type"] != "extra_forbidden")[0]
    # a key that is not in the file is named only where it is what is wrong (missing, unknown)
    field = ".".join(key_path(raw, first["loc"], first["type"] != "value_error")) or "(top level)"
    if first["type"] in ("union_tag_invalid", "union_tag_not_found"):
        tag = first["ctx"]["discriminator"].strip("'")
        if first["type"] == "union_tag_not_found":  # pydantic names no tags when the key is missing
            return InputError(path, f"{field}.{tag}", "this key (it is required)")
        return InputError(path, f"{field}.{tag}", f"one of {first['ctx']['expected_tags']}", first["ctx"].get("tag"))
    if first["type"] == "extra_forbidden":
        kind = raw["powertrain"]["kind"]
        if len(first["loc"]) == 1:
            return InputError(path, field, f"no such component for a {kind} vehicle" + did_you_mean(error, first))
        return InputError(path, field, "no such key" + did_you_mean(error, first))
    if first["type"] == "missing":
        return InputError(path, field, "this key (it is required)")
    expected = first["msg"].removeprefix("Value error, ")
    key, colon, rest = expected.partition(": ")
    if colon and "." in key and " " not in key:
        field, expected = key, rest  # a rule between components names the key it is about
    expected = expectation(expected[0].lower() + expected[1:]) if expected else expected
    got = first.get("input") if first["type"] != "missing" else None
    got = None if isinstance(got, dict) else got
    return InputError(path, field, expected.removeprefix("input should be "), got)


def did_you_mean(error: ValidationError, extra: dict) -> str:
    """' (did you mean ...?)' naming a required key missing beside the unknown one, if close."""
    parent = extra["loc"][:-1]
    missing = [str(e["loc"][-1]) for e in error.errors() if e["type"] == "missing" and e["loc"][:-1] == parent]
    close = difflib.get_close_matches(str(extra["loc"][-1]), missing, n=1)
    if close:
        return f" (did you mean {close[0]!r}?)"
    return f" (missing here: {', '.join(missing)})" if missing else " (see the shipped vehicles for the allowed keys)"


def key_path(raw: object, location: tuple, name_absent_last: bool = True) -> list[str]:
    """The error location as keys of the file: pydantic inserts the chosen variant's tag
    (``battery.internal_resistance.soc_initial``), which is no key the user wrote. The last part,
    absent from the file, is named if ``name_absent_last`` (a missing or unknown key); a rule
    between a component's keys ends at the tag (``control.honda_ima``), the component is named."""
    keys, node = [], raw
    for i, part in enumerate(location):
        if isinstance(node, dict) and part in node:
            keys.append(shown_key(part))
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            keys.append(str(part))
            node = node[part]
        elif (i == len(location) - 1 and name_absent_last) or not isinstance(node, dict):
            keys.append(shown_key(part))
    return keys


def shown_key(key: object) -> str:
    """A key as an error names it: quoted if it has a space in it (the error's one line would name
    'mass_kg ' as mass_kg, the key it is not)."""
    text = str(key)
    return repr(text) if any(character.isspace() for character in text) else text


def table_path(name: str, vehicle_dir: Path, field: str, source: str) -> Path:
    """A table named in a vehicle file: beside that file first, then among the shipped tables."""
    for candidate in (vehicle_dir / name, Path(str(SHIPPED_DATA / name))):
        try:
            if candidate.is_file():
                return candidate
        except OSError as error:  # a name too long for the file system, say
            raise InputError(source, field, f"a table file name the file system accepts ({error.strerror})",
                             name) from None
    raise InputError(source, field, f"an existing table file (looked for {name!r} beside the vehicle file "
                                    "and among hevsim's tables)")


def located_table(source: str, name: str) -> Path:
    """The file the vehicle file ``source`` reads its table ``name`` from (``table_path``); the
    name as given where it finds none (a vehicle made in code)."""
    try:
        return table_path(name, Path(source).parent, "", source)
    except InputError:
        return Path(name)


def build(spec: VehicleBase, vehicle_dir: Path, source: str, tables_read: list[Path]) -> Vehicle:
    from .kinds import BUILDERS, check_built

    def table(field: str, name: str) -> Path:
        path = table_path(name, vehicle_dir, field, source)
        tables_read.extend((vehicle_dir / name, path))  # a table appearing beside the file counts as a change
        return path

    parameters, maps = BUILDERS[spec.powertrain.kind](spec, table)
    check_built(source, spec.powertrain.kind, parameters, maps, spec, lambda name: located_table(source, name))
    for array in (parameters, *maps):  # shared by every caller of the cache: nobody may change it
        array.flags.writeable = False
    return Vehicle(spec, parameters, maps, source)


def battery_tables(spec: VehicleBase, table) -> tuple[np.ndarray, ...]:
    """The battery's SOC knots, Voc(SOC) and the two resistances R(SOC), of the pack."""
    b = spec.battery
    if isinstance(b, ConstantVoltageBattery):
        flat = np.array([b.voltage_v, b.voltage_v])
        return np.array([0.0, 1.0]), flat, np.zeros(2), np.zeros(2)
    path = table("battery.table_file", b.table_file)
    columns = ("voc_module_V", "r_discharge_module_ohm", "r_charge_module_ohm")
    soc, voc, r_dis, r_chg = tables.curve(path, "soc", columns)
    tables.require(path, "soc", soc, "values in [0, 1]", (soc >= 0.0) & (soc <= 1.0))
    for column, values in zip(columns, (voc, r_dis, r_chg), strict=True):
        tables.require(path, column, values, "values > 0", values > 0.0)
    for column, values in zip(columns[1:], (r_dis, r_chg), strict=True):
        tables.require(path, column, values, f"resistances at which a module's short-circuit current Voc/R is at "
                       f"least {tables.MIN_SHORT_CIRCUIT_A:g} A (ohms, not milliohms?)",
                       voc >= tables.MIN_SHORT_CIRCUIT_A * values)
    voltage_rises_with_charge(path, voc)
    n = b.modules_in_series
    return soc, voc * n, r_dis * n, r_chg * n


# How far, as a share of the voltage, a module's open-circuit voltage may dip below the highest
# before it as the SOC rises: a measured plateau's noise, not a column by depth of discharge
# (the Insight's falls by 13 % from full to empty).
OCV_DIP = 0.005


def voltage_rises_with_charge(path: Path, voc: np.ndarray) -> None:
    """A module's open-circuit voltage, in the table's order of rising SOC, not falling beyond
    ``OCV_DIP``: every chemistry's rises with its charge (or holds, as a flat LFP plateau does). A
    column listed by depth of discharge had run the Insight as if its pack grew weaker the more it held."""
    falling = np.flatnonzero(voc < np.maximum.accumulate(voc) * (1.0 - OCV_DIP))
    if falling.size:
        row = int(falling[0])
        raise InputError(path, f"voc_module_V (line {row + 2})", "an open-circuit voltage that does not fall as soc "
                         "rises (a column by depth of discharge?)", float(voc[row]))


def value_at(spec: VehicleBase, path: str) -> float | None:
    """The value at a dotted key, or None where this vehicle's chosen models have no such key."""
    node = spec
    for key in path.split("."):
        node = getattr(node, key, None)
        if node is None:
            return None
    return float(node)
