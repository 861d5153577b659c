"""``simulate_batch``: thousands of variants of one vehicle on one cycle, on every core.

A variant is the vehicle with some of its schema values changed: ``overrides`` maps dotted
schema paths (``chassis.mass_kg``, ``battery.capacity_ah``, ``control.soc_low``,
``transmission.final_drive_ratio``, ``motor.torque_scale``, ...) to one value per variant.
Each variant becomes one row of a parameter matrix (columns: the topology's ``P``); threads, one
per core, take turns of rows through the very compiled ``run`` that ``simulate`` calls (it
releases the GIL), without a trace; the run totals (one row per variant) are summarised into a
DataFrame with the fields of ``Summary``. Variants go through in chunks, so memory stays bounded
however many there are.
"""

from __future__ import annotations

import functools
import itertools
import math
import typing
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
import pandas as pd
from pydantic import BaseModel, ValidationError
from tqdm import tqdm

from .cycles import DriveCycle
from .errors import InputError, check_unmasked, expectation
from .limits import check_variants
from .powertrains import TOPOLOGIES
from .simulate import (as_cycle, as_vehicle, check_dp_start, check_dt, check_flag, check_strategy, initial_soc,
                       prepared_cycle, simulate, summary_of)
from .vehicles import Vehicle
from .vehicles.tables import MAX_BRAKE_EFFICIENCY
from .vehicles.kinds import SLOTS, check_built, shaping_tables
from .vehicles.loader import located_table

SOURCE = "simulate_batch"
CHUNK_VARIANTS = 1024   # variants per parallel pass: memory bound, one progress-bar tick each
# Variants per thread's turn: a turn costs one call of the compiled loop (tens of microseconds),
# and turns this short keep both threads busy to the chunk's end whatever each variant costs.
TURN_VARIANTS = 16


def factorial(values: dict[str, object]) -> dict[str, np.ndarray]:
    """The full factorial of ``{path: values}``: every combination once, the first path varying
    slowest. Returns ``{path: array}``, all of length ∏ len(values), ready for ``simulate_batch``."""
    if not isinstance(values, dict):
        raise InputError("factorial", "values", "a dict of schema path -> values", type(values).__name__)
    columns = [np.atleast_1d(numeric_column(path, v, "finite numbers", "factorial")) for path, v in values.items()]
    for path, column in zip(values, columns, strict=True):
        if column.size == 0:  # a product of none: no variant at all
            raise InputError("factorial", path, "at least one value", [])
    check_variants("factorial", "values", math.prod(column.size for column in columns))  # exact: 10^400 too
    grids = np.meshgrid(*columns, indexing="ij")
    return {path: grid.ravel() for path, grid in zip(values, grids, strict=True)}


@dataclass(frozen=True)
class Variants:
    """Checked overrides: for each schema path, one float per variant (``count`` of them)."""

    columns: dict[str, np.ndarray]
    count: int


def simulate_batch(vehicle: Vehicle | str | Path, cycle: DriveCycle | str | Path,
                   overrides: dict[str, object], dt: float | None = None, workers: int | None = None, *,
                   progress: bool | None = None, strategy: str | None = None) -> pd.DataFrame:
    """Run every variant of ``vehicle`` given by ``overrides`` over ``cycle`` with a fixed step
    of ``dt`` s (default: the vehicle's converged step, as for ``simulate``); one summary row
    per variant.

    ``overrides`` maps schema paths (the keys of ``SLOTS``) to arrays of equal length, one
    value per variant; a scalar applies to every variant, and ``factorial`` builds a full
    factorial. Values are checked against the schema: an unknown path or a value out of range
    raises ``InputError`` naming the path and what is allowed. ``workers`` threads (default:
    one per core) share the variants. No trace is kept; ``variant`` gives any one variant as a
    vehicle to ``simulate`` with its trace. ``progress``: a progress bar (default: for batches
    of more than one chunk, on a terminal). The DataFrame has a column per override path, then
    the fields of ``Summary``, nested ones flattened (``time_in_mode_s.assist``,
    ``energy_balance_j.fuel_j``, ``vehicle.mass_kg``). ``strategy`` (see ``simulate``) drives
    every variant by an optimiser instead: "dp" gives each variant's own optimum, a design
    sweep of optimal fuel; those run one after another, each optimiser on every core.
    """
    vehicle, cycle, dt = as_vehicle(vehicle), as_cycle(cycle), check_dt(dt)
    progress = None if progress is None else check_flag("progress", progress)
    variants = checked_variants(vehicle, overrides)
    if check_strategy(vehicle, strategy) != vehicle.strategy:
        return optimised_batch(vehicle, cycle, variants, dt, workers, progress, strategy)
    topology = TOPOLOGIES[vehicle.kind]
    declaration, lay = topology.DECLARATION, topology.DECLARATION.layout
    run = topology.STRATEGIES[vehicle.strategy].run
    prepared = prepared_cycle(cycle, dt)
    speed = np.ascontiguousarray(prepared.uniform.speed_mps)
    no_trace = np.zeros((1, lay.n_columns))  # not written: no run here records
    chunks = []
    with ThreadPoolExecutor(thread_count(workers)) as pool, \
            tqdm(total=variants.count, unit="variant", disable=progress_off(progress, variants.count)) as bar:
        for start in range(0, variants.count, CHUNK_VARIANTS):
            stop = min(start + CHUNK_VARIANTS, variants.count)
            parameters = parameter_rows(vehicle, variants, start, stop)
            states = np.array([topology.initial_state(row, speed[0]) for row in parameters])
            totals = np.zeros((stop - start, lay.n_totals))
            scratch = np.zeros((stop - start, lay.n_scratch))
            cells = np.zeros((stop - start, topology.CELLS), dtype=np.int64)

            def turn(rows: slice) -> None:
                run(parameters[rows], vehicle.maps, speed, prepared.grade_distance_m, prepared.grade,
                    prepared.band_low_mps, prepared.band_high_mps, dt, states[rows], totals[rows], no_trace,
                    scratch[rows], cells[rows], False)

            list(pool.map(turn, [slice(i, i + TURN_VARIANTS) for i in range(0, stop - start, TURN_VARIANTS)]))
            summary = summary_of(totals, vehicle, parameters, cycle, prepared, dt, initial_soc(declaration, parameters))
            chunks.append(pd.DataFrame(summary.flat(), index=range(start, stop)))
            bar.update(stop - start)
    return pd.concat([pd.DataFrame(variants.columns), pd.concat(chunks)], axis=1)


def optimised_batch(vehicle: Vehicle, cycle: DriveCycle, variants: Variants, dt: float, workers: int | None,
                    progress: bool | None, strategy: str) -> pd.DataFrame:
    """``simulate_batch`` by an optimising strategy: each variant ``simulate``d in turn."""
    rows = []
    shown = (None if variants.count > 1 else True) if progress is None else not progress  # each takes a while
    vehicles = [Vehicle(vehicle.spec, parameters, vehicle.maps, vehicle.source)
                for parameters in parameter_rows(vehicle, variants, 0, variants.count)]
    if strategy == "dp":  # every variant's start checked before the first runs, named as the batch's
        for one in vehicles:
            try:
                check_dp_start(one, one.parameters, None)
            except InputError as error:
                raise InputError(SOURCE, error.field, error.expected, error.got) from None
    with numba_threads(workers), tqdm(total=variants.count, unit="variant", disable=shown) as bar:
        for one in vehicles:
            rows.append(simulate(one, cycle, dt, trace=False, strategy=strategy).summary.flat())
            bar.update()
    return pd.concat([pd.DataFrame(variants.columns), pd.DataFrame(rows)], axis=1)


def variant(vehicle: Vehicle | str | Path, overrides: dict[str, object], index: int) -> Vehicle:
    """Variant ``index`` of a batch as a vehicle of its own, say to ``simulate`` it with a
    trace: its schema values changed, its parameters exactly those the batch runs."""
    vehicle = as_vehicle(vehicle)
    variants = checked_variants(vehicle, overrides)
    if not (isinstance(index, int | np.integer) and not isinstance(index, bool) and 0 <= index < variants.count):
        raise InputError(SOURCE, "index", f"a variant from 0 to {variants.count - 1}", index)
    chosen = {path: float(column[index]) for path, column in variants.columns.items()}
    return Vehicle(variant_spec(vehicle, chosen), parameter_rows(vehicle, variants, index, index + 1)[0],
                   vehicle.maps, vehicle.source)


def variant_spec(vehicle: Vehicle, chosen: dict[str, float]) -> BaseModel:
    """The vehicle's schema with the ``chosen`` values, validated whole (the rules between its
    parts too, such as control.soc_low above battery.soc_min); ``InputError`` naming the paths."""
    values = {path: schema_value(owner_of(vehicle, path), path.rpartition(".")[2], value)
              for path, value in chosen.items()}
    try:
        return type(vehicle.spec).model_validate(with_values(vehicle.spec.model_dump(), values))
    except ValidationError as error:
        rule = expectation(error.errors()[0]["msg"].removeprefix("Value error, "))
        raise InputError(SOURCE, " and ".join(chosen), rule, None if ", got " in rule else list(chosen.values())) \
            from None


def checked_variants(vehicle: Vehicle, overrides: dict[str, object]) -> Variants:
    """``overrides`` as one float array per path, all of one length; every path one this
    vehicle has and a batch can vary, every value inside the schema's range. ``InputError``
    naming the path otherwise."""
    if not isinstance(overrides, dict):
        raise InputError(SOURCE, "overrides", "a dict of schema path -> values", type(overrides).__name__)
    if not overrides:
        raise InputError(SOURCE, "overrides", "at least one schema path and its values, such as "
                                              "{'chassis.mass_kg': [900.0, 1000.0]}", {})
    columns = {}
    for path, given in overrides.items():
        if not isinstance(path, str):
            raise InputError(SOURCE, "overrides", "schema paths as text, such as 'chassis.mass_kg'", path)
        owner = owner_of(vehicle, path)
        columns[path] = numeric_column(path, given, f"finite numbers, one per variant, each {allowed(owner, path)}")
    count = variant_count(columns)
    variants = Variants({path: np.broadcast_to(column, count) for path, column in columns.items()}, count)
    for owner_path in {path.rpartition(".")[0] for path in columns}:
        check_ranges(vehicle, owner_path, {p: c for p, c in variants.columns.items()
                                           if p.rpartition(".")[0] == owner_path})
    where = functools.cache(functools.partial(located_table, vehicle.source))  # each table found once
    for index in rule_rows(variants):  # the rules between parts
        try:
            variant_spec(vehicle, {path: float(values[index]) for path, values in variants.columns.items()})
            check_built(SOURCE, vehicle.kind, parameter_rows(vehicle, variants, index, index + 1)[0], vehicle.maps,
                        vehicle.spec, where)
        except InputError as error:
            if variants.count == 1:
                raise
            table = "" if error.source in (SOURCE, vehicle.source) else f"{error.source}: "  # a table's axis
            raise InputError(SOURCE, f"variant {index}: {table}{error.field}", error.expected, error.got) from None
    check_heating_value(vehicle, variants)
    return variants


def rule_rows(variants: Variants) -> list[int]:
    """The variants in which to check the rules between a vehicle's parts. Each rule holds or
    fails monotonically in each value it reads (soc_low < soc_high, the pack's voltage within
    its limits, ...), so on a full grid of the paths' values (``factorial``) it holds everywhere
    if it holds at the grid's corners; otherwise (values varied together, row by row) each
    distinct variant is checked: a pair in the middle of two sweeps may break a rule that
    neither sweep's ends do."""
    table = np.column_stack(list(variants.columns.values()))
    distinct, first = np.unique(table, axis=0, return_index=True)
    levels = [np.unique(column) for column in table.T]
    if len(distinct) < np.prod([len(level) for level in levels], dtype=float):
        return sorted(int(i) for i in first)
    row_of = {tuple(row): int(i) for row, i in zip(distinct, first, strict=True)}
    corners = itertools.product(*[{level[0], level[-1]} for level in levels])
    return sorted({row_of[corner] for corner in corners})


def check_heating_value(vehicle: Vehicle, variants: Variants) -> None:
    """A fuel map gives grams: a lower heating value than its own makes each gram do more work,
    and below some value the engine beats any combustion engine (``tables.MAX_BRAKE_EFFICIENCY``;
    the loader holds a file's own value to it)."""
    column = variants.columns.get("engine.fuel_lhv_j_per_g")
    if column is None or getattr(vehicle.spec.engine, "model", "fuel_map") == "efficiency_curve":
        return  # an efficiency curve gives the fuel's energy, and its grams follow the value
    lowest = vehicle.spec.engine.fuel_lhv_j_per_g * vehicle.peak_brake_efficiency / MAX_BRAKE_EFFICIENCY
    if column.min() < lowest:
        raise InputError(SOURCE, "engine.fuel_lhv_j_per_g", f"at least {lowest:.0f} J/g: below it this engine's fuel "
                         f"map would have a brake efficiency above {MAX_BRAKE_EFFICIENCY:.0%}", float(column.min()))


def numeric_column(path: str, given: object, expected: str, source: str = SOURCE) -> np.ndarray:
    """``given`` (a number or a 1-D sequence of numbers) as a float array: text ("1000"), bools,
    None and nested sequences are refused, not converted (``InputError`` from ``source``)."""
    check_unmasked(source, path, given)  # the values under a mask would run as variants
    try:
        values = np.asarray(given)
    except (ValueError, TypeError):  # a ragged list
        values = np.asarray([None], dtype=object)
    if values.dtype.kind not in "iuf" or values.ndim > 1 or not np.all(np.isfinite(values)):
        raise InputError(source, path, expected, shown(given, values))
    return values.astype(float)


def shown(given: object, values: np.ndarray) -> object:
    """What an error says it got: a few numbers as given; of many, the first that is not finite."""
    if values.dtype.kind in "iuf" and values.ndim <= 1 and values.size > 8:
        return f"{values.size} values, among them {values[~np.isfinite(values)][0]}"
    return given if values.size <= 8 and values.dtype.kind != "O" else type(given).__name__


def variant_count(columns: dict[str, np.ndarray]) -> int:
    """The common length of the value arrays (a scalar fits any); ``InputError`` if they differ."""
    lengths = {path: column.size for path, column in columns.items() if column.ndim == 1}
    if len(set(lengths.values())) > 1:
        raise InputError(SOURCE, "overrides", "arrays of one length, one value per variant", lengths)
    count = next(iter(lengths.values()), 1)
    if count == 0:
        raise InputError(SOURCE, "overrides", "at least one variant", 0)
    check_variants(SOURCE, "overrides", count)
    return count


def owner_of(vehicle: Vehicle, path: str) -> BaseModel:
    """The part of the vehicle's schema that holds ``path`` (its ``control`` for
    ``control.soc_low``); ``InputError`` if a batch cannot vary ``path`` on this vehicle."""
    if any(character.isspace() for character in path):  # an error's one line would name 'mass_kg ' as mass_kg
        raise InputError(SOURCE, repr(path), "a schema path with no spaces in or around it")
    slots, fixed = slots_of(vehicle), shaping_tables(vehicle)
    if path in fixed:
        raise InputError(SOURCE, path, f"a value a batch can vary on {vehicle.name}, not one that shapes the "
                                       "tables made when it is loaded (give it in a vehicle file)")
    owner = schema_owner(vehicle.spec, path) if path in slots else None
    if owner is None:
        known = ", ".join(p for p in slots if p not in fixed and schema_owner(vehicle.spec, p) is not None)
        raise InputError(SOURCE, path, f"a value a batch can vary on {vehicle.name}: one of {known}")
    return owner


def schema_owner(spec: BaseModel, path: str) -> BaseModel | None:
    """The schema model holding the last key of ``path``; None if this spec has no such key
    (a gain of the other driver model, the thermal model of an engine without one) or leaves it
    out for another (a drag coefficient where the road load is given by coast-down coefficients)."""
    *parents, name = path.split(".")
    owner: object = spec
    for part in parents:
        owner = getattr(owner, part, None)
    has_key = isinstance(owner, BaseModel) and name in type(owner).model_fields
    return owner if has_key and getattr(owner, name) is not None else None


def check_ranges(vehicle: Vehicle, owner_path: str, columns: dict[str, np.ndarray]) -> None:
    """Validate each distinct combination of these values (all of one owner) with the schema's
    own model of that owner: its ranges and its cross-field rules (soc_low below soc_high)."""
    owner = owner_of(vehicle, next(iter(columns)))
    names = [path.rpartition(".")[2] for path in columns]
    table = np.column_stack(list(columns.values()))
    distinct = np.unique(table[:, 0])[:, None] if len(names) == 1 else np.unique(table, axis=0)
    base = owner.model_dump()
    for row in distinct:
        values = {name: schema_value(owner, name, value) for name, value in zip(names, row.tolist(), strict=True)}
        try:
            type(owner).model_validate({**base, **values})
        except ValidationError as error:
            raise range_error(owner, owner_path, names, row, error) from None


def schema_value(owner: BaseModel, name: str, value: float) -> float | int:
    """A batch's value as the schema's field takes it: a whole number as an int for a count
    (the schema is strict: 30.0 is no number of teeth, and 30.5 stays a float, to be refused)."""
    return int(value) if whole_numbers(owner, name) and float(value).is_integer() else value


def whole_numbers(owner: BaseModel, name: str) -> bool:
    return type(owner).model_fields[name].annotation is int


def range_error(owner: BaseModel, owner_path: str, names: list[str], row: np.ndarray,
                error: ValidationError) -> InputError:
    """The schema's complaint about one combination of values, as an ``InputError`` naming the
    path and its range (or, for a rule between values, the paths and the rule)."""
    first = error.errors()[0]
    name = str(first["loc"][0]) if first["loc"] else None
    rule = first["msg"].removeprefix("Value error, ")
    if name in names:
        path = f"{owner_path}.{name}"
        # a bound, or a validator's own rule (5e-324 is inside (0, 0.05] but vanishingly small)
        return InputError(SOURCE, path, rule if first["type"] == "value_error" else allowed(owner, path),
                          float(row[names.index(name)]))
    paths = " and ".join(f"{owner_path}.{n}" for n in names)
    key, colon, rest = rule.partition(": ")
    if colon and "." in key and " " not in key:  # a rule that names the key it is about, as the loader reads it
        paths, rule = key, rest
    # a rule that names the value it found says what it got: not a second "got"
    return InputError(SOURCE, paths, expectation(rule), None if ", got " in rule else row.tolist())


def limits(owner: BaseModel, path: str) -> dict[str, float]:
    """The schema's bounds on ``path``, by kind: ``{"gt": 100.0, "le": 50000.0}``."""
    found = {}
    for rule in field_rules(type(owner).model_fields[path.rpartition(".")[2]]):
        found.update({kind: getattr(rule, kind) for kind in ("gt", "ge", "lt", "le")
                      if getattr(rule, kind, None) is not None})
    return found


def field_rules(field) -> list:
    """A schema field's bounds (``Gt(1.0)``, ``Le(1e5)``); of an optional one (``X | None``),
    the bounds of its ``X``."""
    if field.metadata:
        return field.metadata
    return [rule for arg in typing.get_args(field.annotation) for info in getattr(arg, "__metadata__", ())
            for rule in getattr(info, "metadata", ())]


def allowed(owner: BaseModel, path: str) -> str:
    """The schema's range for ``path`` as text: 'a value in (100, 50000]', 'a whole number in [5, 500]'."""
    bounds = limits(owner, path)
    low = f"[{bounds['ge']:g}" if "ge" in bounds else f"({bounds['gt']:g}" if "gt" in bounds else "(-inf"
    high = f"{bounds['le']:g}]" if "le" in bounds else f"{bounds['lt']:g})" if "lt" in bounds else "inf)"
    kind = "a whole number" if whole_numbers(owner, path.rpartition(".")[2]) else "a value"
    return f"{kind} in {low}, {high}"


def parameter_rows(vehicle: Vehicle, variants: Variants, start: int, stop: int) -> np.ndarray:
    """Parameter vectors of variants ``start`` to ``stop − 1``: the vehicle's own, each
    overridden value converted to SI as the loader converts it."""
    rows = np.tile(vehicle.parameters, (stop - start, 1))
    for path, column in variants.columns.items():
        slot = slots_of(vehicle)[path]
        chosen = column[start:stop]
        converted = chosen / own_value(vehicle, path) if slot.relative else chosen * slot.to_si
        for entry in slot.entries:
            rows[:, entry] = converted
    return rows


def slots_of(vehicle: Vehicle) -> dict:
    """Schema path -> parameter slot, for this vehicle's kind."""
    return SLOTS[vehicle.kind]


def own_value(vehicle: Vehicle, path: str) -> float:
    """The vehicle's own value at ``path``, in the schema's unit."""
    return getattr(owner_of(vehicle, path), path.rpartition(".")[2])


def with_values(data: dict, values: dict[str, float]) -> dict:
    """The nested dict ``data`` (a dumped schema) with the dotted paths of ``values`` set."""
    for path, value in values.items():
        *parents, name = path.split(".")
        node = data
        for part in parents:
            node = node[part]
        node[name] = value
    return data


def thread_count(workers: int | None) -> int:
    """``workers`` checked: a number of threads from 1 to one per core (None: one per core)."""
    most = numba.config.NUMBA_NUM_THREADS
    whole = isinstance(workers, int | np.integer) and not isinstance(workers, bool | np.bool_)
    if workers is not None and not (whole and 1 <= workers <= most):
        raise InputError(SOURCE, "workers", f"a number of threads from 1 to {most}", workers)
    return most if workers is None else int(workers)


@contextmanager
def numba_threads(workers: int | None) -> Iterator[None]:
    """numba's parallel loops (an optimiser's) on ``workers`` threads (None: one per core), as
    before afterwards."""
    count = thread_count(workers)
    before = numba.get_num_threads()
    numba.set_num_threads(count)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def progress_off(progress: bool | None, count: int) -> bool | None:
    """tqdm's ``disable``: as asked; by default (None) a bar for batches of more than one chunk,
    shown only where tqdm finds a terminal."""
    if progress is None:
        return None if count > CHUNK_VARIANTS else True
    return not progress


