"""Generated inputs (hypothesis): every cycle CSV, vehicle file and batch override either raises
one-line ``InputError`` or simulates to finite results with the SOC in [0, 1] and the energy
balance closed. 500 cases each by default; ``--hypothesis-profile=long`` runs 10,000 (see
tests/conftest.py and the README)."""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st

import hevsim
from hevsim.batch import schema_owner, slots_of
from hevsim.cycles import csv_reader
from hevsim.vehicles.loader import read_vehicle

from ..helpers import DELETE, coast_down_of, edit, spec, value_at

SHORT = hevsim.load_cycle("udds").segment(0.0, 120.0, name="udds_120s")  # a launch, a hill of speed, a stop
CORE = ("distance_m", "fuel_g", "energy_consumed_j", "energy_regen_braking_j", "wheel_energy_positive_j",
        "energy_balance_residual_j", "energy_throughput_j")
BALANCE_TOLERANCE = 1e-6  # of the energy throughput: the balance closes to round-off, each loss from its own model


def assert_physical(summary: dict) -> None:
    """Finite totals, the SOC in [0, 1] (where there is a battery), the energy balance closed."""
    event("simulated")
    for key in CORE:
        assert math.isfinite(summary[key]), (key, summary[key])
    if not math.isnan(summary["soc_min"]):
        assert 0.0 <= summary["soc_min"] <= summary["soc_max"] <= 1.0, (summary["soc_min"], summary["soc_max"])
    assert abs(summary["energy_balance_residual_j"]) <= BALANCE_TOLERANCE * max(summary["energy_throughput_j"], 1.0)


def assert_one_line(error: hevsim.InputError) -> None:
    event("refused")
    assert "\n" not in str(error) and str(error).count(": expected ") >= 1, str(error)


# --- the cycle CSV reader -----------------------------------------------------------------------

HEADERS = ["time_s,speed_mps", "time_s,speed_kmh", "Time_S , Speed_MPH", "time_s,speed_mps,grade",
           "time_s,speed_kmh,grade_percent", "time_s,speed_mps", "time_s,speed_mps,grade_fraction",
           "speed_mps,time_s", "time_s,velocity", "time_s", "time_s,speed_mps,speed_kmh", ""]
ODD_CELLS = ["", " ", "nan", "inf", "-inf", "-1", "abc", '"3"', " 2 ", "1e400", "0x10", "1_000", "True", '"', "1,2",
             "\n", "1e-320", "+5", ".5", "5."]


def column_values(draw, name: str, times: np.ndarray) -> list[str]:
    """Plausible values of one column: a speed that changes by at most 10 m/s², a gentle grade."""
    name = name.strip().lower()
    if name.startswith("grade"):
        scale = 100.0 if name == "grade_percent" else 1.0
        return [repr(draw(st.floats(-0.1, 0.1)) * scale) for _ in times]
    speeds, speed = [], draw(st.floats(0.0, 5.0))
    for step in np.diff(times, prepend=times[0]):
        speed = max(speed + draw(st.floats(-10.0, 10.0)) * float(step), 0.0)
        speeds.append(repr(float(speed)))
    return speeds


@st.composite
def cycle_files(draw) -> str:
    """A header, then rows of increasing times and plausible speeds (and grades), a few cells
    then replaced by odd ones; blank lines, a BOM, CRLF line ends."""
    header = draw(st.one_of(st.sampled_from(HEADERS[:7]), st.sampled_from(HEADERS)))
    names = header.split(",")
    steps = draw(st.lists(st.floats(0.2, 10.0), min_size=draw(st.sampled_from([0, 1, 1, 1])), max_size=25))
    times = np.concatenate(([draw(st.floats(0.0, 100.0))], np.cumsum(steps) + 0.0)) if steps else np.array([0.0])
    columns = [[repr(float(t)) for t in times]] + [column_values(draw, name, times) for name in names[1:]]
    rows = [list(row) for row in zip(*columns)]
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 2, 3]))):
        row, col = draw(st.integers(0, len(rows) - 1)), draw(st.integers(0, len(names) - 1))
        rows[row][col] = draw(st.one_of(st.sampled_from(ODD_CELLS), st.text(max_size=6)))
    if draw(st.booleans()):
        rows.insert(draw(st.integers(0, len(rows))), [""])
    lines = [header] + [",".join(row) for row in rows]
    end = draw(st.sampled_from(["\n", "\r\n"]))
    return draw(st.sampled_from(["", "\ufeff"])) + end.join(lines) + draw(st.sampled_from(["", end]))


@given(cycle_files())
@pytest.mark.filterwarnings("ignore::hevsim.OffSampleStepWarning")  # generated samples fall anywhere
def test_cycle_reader_refuses_cleanly_or_reads_a_cycle_that_simulates(text: str) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "generated.csv"
        path.write_text(text, encoding="utf-8", newline="")
        try:
            cycle = hevsim.load_cycle(path)
        except hevsim.InputError as error:
            assert_one_line(error)
            return
        # The column-wise reader and the row-by-row one read the same numbers.
        header = csv_reader._header(str(path), path)
        row_by_row = csv_reader._checked_rows(str(path), path, header, *csv_reader._columns(str(path), header))
    assert np.array_equal(cycle.time_s, row_by_row["time_s"])
    assert np.all(np.isfinite(cycle.speed_mps)) and np.all(np.diff(cycle.time_s) > 0)
    try:
        summary = hevsim.simulate("thesis", cycle, 1.0, trace=False).summary
    except hevsim.InputError as error:  # a cycle shorter than one step
        assert_one_line(error)
        return
    assert_physical(summary.to_dict())


# --- the vehicle loader -------------------------------------------------------------------------

def leaves(node, prefix=()) -> list[tuple]:
    """Key paths of every value in a parsed vehicle file (list items by index)."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    paths = [prefix] if prefix else []
    for key, value in items:
        paths += leaves(value, (*prefix, key))
    return paths


def values_near(original):
    """Replacements: near the original (mostly valid), or anything a file could hold."""
    near = (st.floats(0.0, 3.0).map(lambda f: original * f) if isinstance(original, int | float)
            and not isinstance(original, bool) else st.nothing())
    anything = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                         st.text(max_size=8), st.none(), st.booleans(), st.just([]), st.just({}), st.just(DELETE))
    return st.one_of(near, near, near, near, anything)


def numeric_leaves(raw) -> list[tuple]:
    """The key paths of the file's numbers: where a plausible edit makes a vehicle that still loads."""
    return [path for path in leaves(raw)
            if isinstance(value_at(raw, path), int | float) and not isinstance(value_at(raw, path), bool)]


@given(st.sampled_from(hevsim.list_vehicles()), st.data())
def test_vehicle_loader_refuses_cleanly_or_loads_a_vehicle_that_simulates(name: str, data) -> None:
    raw = spec(name)
    if data.draw(st.integers(0, 3)) == 0:  # its road load as coast-down coefficients, with a B term
        raw = coast_down_of(raw, data.draw(st.sampled_from(["si", "lbf_mph"])), data.draw(st.floats(0.0, 20.0)))
    for _ in range(data.draw(st.sampled_from([0, 1, 1, 1, 2, 3]))):
        path = data.draw(st.one_of(st.sampled_from(numeric_leaves(raw)), st.sampled_from(leaves(raw))))
        raw = edit(raw, path, data.draw(values_near(value_at(raw, path))))
    if data.draw(st.integers(0, 9)) == 0 and isinstance(raw.get("chassis"), dict):
        raw["chassis"][data.draw(st.sampled_from(["mass", "mass_kgg", "extra"]))] = 1.0
    with tempfile.TemporaryDirectory() as folder:
        file = Path(folder) / "generated.json"
        file.write_text(json.dumps(raw), encoding="utf-8")
        try:
            vehicle = read_vehicle(file, [])
        except hevsim.InputError as error:
            assert_one_line(error)
            return
    assert_physical(hevsim.simulate(vehicle, SHORT, 1.0, trace=False).summary.to_dict())


# --- simulate_batch overrides -------------------------------------------------------------------

@given(st.sampled_from(hevsim.list_vehicles()), st.data())
def test_batch_overrides_refuse_cleanly_or_give_variants_that_simulate(name: str, data) -> None:
    vehicle = hevsim.load_vehicle(name)
    known = [p for p in slots_of(vehicle) if schema_owner(vehicle.spec, p) is not None]
    paths = data.draw(st.lists(st.sampled_from(known + ["chassis.nope", "engine.fuel_map_file"]), min_size=1,
                               max_size=3, unique=True))
    overrides = {}
    for path in paths:
        owner = schema_owner(vehicle.spec, path)
        own = getattr(owner, path.rpartition(".")[2]) if owner is not None else None
        own = own if isinstance(own, int | float) else 1.0  # unset (an efficiency given by a map), or a file name
        near = st.floats(0.0, 2.0).map(lambda f, own=own: own * f)
        odd = st.one_of(st.floats(allow_nan=True), st.integers(-5, 5), st.text(max_size=4), st.none(), st.booleans())
        one = st.one_of(near, near, near, odd)
        overrides[path] = data.draw(st.one_of(one, st.lists(one, min_size=0, max_size=3),
                                              st.lists(near, min_size=2, max_size=2)))
    try:
        frame = hevsim.simulate_batch(vehicle, SHORT, overrides, dt=1.0, workers=1, progress=False)
    except hevsim.InputError as error:
        assert_one_line(error)
        return
    for row in frame.to_dict("records"):
        assert_physical(row)
