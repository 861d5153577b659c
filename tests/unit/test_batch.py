"""simulate_batch: the same summaries as simulate, variant by variant; the overrides mapped as the
loader maps the vehicle file; the full factorial; bad paths and values refused."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numba
import numpy as np
import pytest
from pydantic import ValidationError

import hevsim
from hevsim.batch import checked_variants, parameter_rows, schema_owner
from hevsim.errors import InputError
from hevsim.powertrains.ima_hybrid import P
from hevsim.vehicles.kinds import SLOTS, shaping_tables
from hevsim.vehicles.loader import build

DT = 1.0
CYCLE = "nycc"
# Every kind of override: chassis, battery, the controller, the final drive, the motor size.
OVERRIDES = {
    "chassis.mass_kg": [900.0, 1000.0, 1250.0, 1400.0],
    "battery.capacity_ah": [6.0, 4.0, 9.5, 6.5],
    "control.soc_low": [0.2, 0.35, 0.25, 0.3],
    "transmission.final_drive_ratio": [3.21, 2.9, 3.6, 4.1],
    "motor.torque_scale": [1.0, 0.7, 1.5, 2.0],
}
FIGURES = ("fuel_g", "distance_m", "soc_end", "soc_min", "fuel_energy_j", "energy_regen_braking_j",
           "energy_charge_engine_j", "energy_consumed_j", "energy_assist_j", "wheel_energy_braking_j",
           "engine_on_s", "time_outside_epa_band_s")


def flat(summary: hevsim.Summary | dict) -> dict:
    """A summary's fields as the batch's columns: nested dicts flattened with a dotted prefix."""
    out = {}
    for name, value in (summary if isinstance(summary, dict) else summary.to_dict()).items():
        if isinstance(value, dict):
            out.update({f"{name}.{key}": inner for key, inner in flat(value).items()})
        else:
            out[name] = value
    return out


def assert_same(row, summary: hevsim.Summary) -> None:
    """Every field of ``summary`` equal in ``row``, numbers to 1e-9 relative."""
    for name, expected in flat(summary).items():
        got = row[name]
        if isinstance(expected, (str, bool)):
            assert got == expected, name
        elif math.isnan(expected):
            assert math.isnan(got), name
        else:
            assert got == pytest.approx(expected, rel=1e-9, abs=1e-9), name


@pytest.fixture(scope="module")
def insight_batch():
    return hevsim.simulate_batch("insight2000", CYCLE, OVERRIDES, dt=DT)


def test_batch_equals_simulate_for_every_variant(insight_batch) -> None:
    assert len(insight_batch) == 4
    for i in range(4):
        assert_same(insight_batch.iloc[i], hevsim.simulate(hevsim.variant("insight2000", OVERRIDES, i), CYCLE,
                                                           DT, trace=False).summary)
    assert insight_batch["fuel_g"].nunique() == 4  # the variants really differ


def test_batch_equals_simulate_of_an_edited_vehicle_file(tmp_path) -> None:
    """Variant 2 of the batch against the vehicle file edited by hand and loaded as usual."""
    data = json.loads(hevsim.load_vehicle("insight2000").spec.model_dump_json())
    data["chassis"]["mass_kg"], data["battery"]["capacity_ah"], data["control"]["soc_low"] = 1250.0, 9.5, 0.25
    data["motor"]["torque_scale"] = 1.5
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    overrides = {k: v[2:3] for k, v in OVERRIDES.items() if k != "transmission.final_drive_ratio"}
    row = hevsim.simulate_batch("insight2000", CYCLE, overrides, dt=DT).iloc[0]
    summary = hevsim.simulate(hevsim.load_vehicle(path), CYCLE, DT, trace=False).summary
    for name in FIGURES:
        assert row[name] == pytest.approx(getattr(summary, name), rel=1e-9), name


def test_thesis_batch_equals_simulate() -> None:
    overrides = {"chassis.mass_kg": [1500.0, 1200.0], "control.regen_min_speed_kmh": [16.0, 8.0],
                 "control.assist_min_throttle": [0.5, 0.3]}
    batch = hevsim.simulate_batch("thesis", "udds", overrides, dt=0.5)
    for i in range(2):
        assert_same(batch.iloc[i], hevsim.simulate(hevsim.variant("thesis", overrides, i), "udds", 0.5,
                                                   trace=False).summary)


def test_columns_are_the_overrides_then_the_summary_fields(insight_batch) -> None:
    summary = hevsim.simulate("insight2000", CYCLE, DT, trace=False).summary
    assert list(insight_batch.columns) == list(OVERRIDES) + list(flat(summary))
    np.testing.assert_array_equal(insight_batch["chassis.mass_kg"], OVERRIDES["chassis.mass_kg"])
    np.testing.assert_array_equal(insight_batch["vehicle.mass_kg"], OVERRIDES["chassis.mass_kg"])


def test_one_worker_gives_the_same_rows(insight_batch) -> None:
    before = numba.get_num_threads()
    one = hevsim.simulate_batch("insight2000", CYCLE, OVERRIDES, dt=DT, workers=1)
    assert one.equals(insight_batch)
    assert numba.get_num_threads() == before


def test_more_variants_than_a_chunk(monkeypatch) -> None:
    """Chunks join up: the rows of a batch cut into chunks of 3 are those of one pass."""
    overrides = {"chassis.mass_kg": np.linspace(900.0, 1400.0, 7)}
    whole = hevsim.simulate_batch("insight2000", CYCLE, overrides, dt=DT)
    monkeypatch.setattr(hevsim.batch, "CHUNK_VARIANTS", 3)
    chunked = hevsim.simulate_batch("insight2000", CYCLE, overrides, dt=DT, progress=False)
    assert chunked.equals(whole)


def test_threads_turns_join_up(monkeypatch) -> None:
    """Turns of 2 rows, the last one short, shared by a thread per core, give the rows of one turn."""
    overrides = {"chassis.mass_kg": np.linspace(900.0, 1400.0, 7)}
    monkeypatch.setattr(hevsim.batch, "TURN_VARIANTS", 7)
    whole = hevsim.simulate_batch("insight2000", CYCLE, overrides, dt=DT, workers=1)
    monkeypatch.setattr(hevsim.batch, "TURN_VARIANTS", 2)
    assert hevsim.simulate_batch("insight2000", CYCLE, overrides, dt=DT).equals(whole)


def test_a_scalar_override_applies_to_every_variant() -> None:
    batch = hevsim.simulate_batch("insight2000", CYCLE, {"chassis.mass_kg": [900.0, 1100.0],
                                                        "battery.capacity_ah": 8.0}, dt=DT)
    assert list(batch["battery.capacity_ah"]) == [8.0, 8.0]


def test_factorial_every_combination_first_path_slowest() -> None:
    grid = hevsim.factorial({"chassis.mass_kg": [900.0, 1000.0, 1100.0], "battery.capacity_ah": [5.0, 6.0],
                             "control.soc_low": [0.2, 0.3, 0.4, 0.5]})
    assert list(grid) == ["chassis.mass_kg", "battery.capacity_ah", "control.soc_low"]
    assert all(column.shape == (24,) for column in grid.values())
    rows = list(zip(*grid.values()))
    assert len(set(rows)) == 24
    assert rows[:5] == [(900.0, 5.0, 0.2), (900.0, 5.0, 0.3), (900.0, 5.0, 0.4), (900.0, 5.0, 0.5), (900.0, 6.0, 0.2)]
    assert rows[-1] == (1100.0, 6.0, 0.5)


def perturbed(owner, name: str, value: float, accepted=lambda candidate: True) -> float:
    """A value other than ``value`` that the schema accepts for this key, and ``accepted`` (the
    rules between parts: the Geo engine, idling 19.8 % below its tables, may idle no lower)."""
    steps = (value + 1, value - 1) if isinstance(value, int) else \
        (value * 0.95, value * 1.05, value - 0.01, value + 0.01)
    for candidate in steps:
        try:
            type(owner).model_validate({**owner.model_dump(), name: candidate})
        except ValidationError:
            continue
        if accepted(candidate):
            return candidate
    raise AssertionError(f"no valid value near {value} for {name}")


def batch_accepts(vehicle, path: str, value: float) -> bool:
    try:
        checked_variants(vehicle, {path: [value]})
    except hevsim.InputError:
        return False
    return True


@pytest.mark.parametrize("name", hevsim.list_vehicles())
def test_every_slot_sets_what_the_loader_sets(name: str) -> None:
    """For each value a batch can vary: the batch's parameter row equals the loader's vector of
    the vehicle file with that value changed (the final drive: the same overall ratios); a count
    (the planet's teeth) as a whole number; and the tables the batch runs with are the ones the
    loader builds from that file (a default downshift schedule had stayed the file's when the
    final drive, a wheel or the launch speed changed)."""
    vehicle = hevsim.load_vehicle(name)
    paths = [path for path in SLOTS[vehicle.kind] if schema_owner(vehicle.spec, path) is not None
             and path not in shaping_tables(vehicle)]  # refused: test_bad_input
    assert "chassis.mass_kg" in paths
    if vehicle.kind == "ima_parallel":
        assert {"battery.capacity_ah", "control.soc_low", "transmission.final_drive_ratio",
                "motor.torque_scale"} <= set(paths)
    for path in paths:
        owner = schema_owner(vehicle.spec, path)
        key = path.rpartition(".")[2]
        value = perturbed(owner, key, getattr(owner, key), lambda v, path=path: batch_accepts(vehicle, path, v))
        row = parameter_rows(vehicle, checked_variants(vehicle, {path: [value]}), 0, 1)[0]
        data = vehicle.spec.model_dump()
        node = data
        for part in path.split(".")[:-1]:
            node = node[part]
        node[key] = value
        spec = type(vehicle.spec).model_validate(data)
        if path == "transmission.final_drive_ratio":
            np.testing.assert_allclose(vehicle.maps.overall_ratios * row[P.FINAL_DRIVE_SCALE],
                                       np.asarray(spec.transmission.gear_ratios) * value, rtol=1e-15)
            row[P.FINAL_DRIVE_SCALE] = 1.0
        loaded = build(spec, Path(vehicle.source).parent, vehicle.source, [])
        np.testing.assert_array_equal(row, loaded.parameters, err_msg=path)
        for field, batch_table, loaded_table in zip(vehicle.maps._fields, vehicle.maps, loaded.maps, strict=True):
            if not (path == "transmission.final_drive_ratio" and field == "overall_ratios"):
                # (the power split reads its fuel map through the heating value: round-off)
                np.testing.assert_allclose(batch_table, loaded_table, rtol=1e-12, err_msg=f"{path}: {field}")


@pytest.mark.parametrize(("overrides", "field", "expected"), [
    ({"chassis.mass_kilograms": [1000.0]}, "chassis.mass_kilograms", "one of chassis.mass_kg"),
    ({"engine.fuel_map_file": [1.0]}, "engine.fuel_map_file", "a value a batch can vary"),
    # a key of the other strategy (insight2000 runs Honda's, this is the thesis's rules')
    ({"control.assist_min_throttle": [0.5]}, "control.assist_min_throttle", "a value a batch can vary"),
    ({"chassis.mass_kg": [1000.0, 60_000.0]}, "chassis.mass_kg", "a value in (100, 50000]"),
    ({"control.soc_low": [0.2, -0.1]}, "control.soc_low", "a value in [0, 1]"),
    ({"battery.capacity_ah": [6.0, np.nan]}, "battery.capacity_ah", "finite numbers"),
    ({"control.soc_low": [0.5, 0.7], "control.soc_high": [0.8, 0.6]}, "control.soc_low and control.soc_high",
     "soc_high to exceed soc_low"),
    ({"chassis.mass_kg": [900.0, 1000.0], "battery.capacity_ah": [5.0, 6.0, 7.0]}, "overrides", "one length"),
])
def test_bad_overrides_name_the_path_and_what_is_allowed(overrides, field, expected) -> None:
    with pytest.raises(InputError) as raised:
        hevsim.simulate_batch("insight2000", CYCLE, overrides, dt=DT)
    assert raised.value.field == field
    assert expected in raised.value.expected


def test_a_count_is_varied_in_whole_numbers() -> None:
    """The planet's teeth: 30 as the shipped file gives it, 26 and 34 beside it; 30.5 teeth is no
    count, and a ring smaller than its sun breaks the gear set's own rule."""
    batch = hevsim.simulate_batch("prius_jpn", CYCLE, {"planetary.sun_teeth": [26.0, 30.0, 34.0]}, dt=DT)
    assert batch.loc[1, "fuel_g"] == hevsim.simulate("prius_jpn", CYCLE, DT, trace=False).summary.fuel_g
    assert batch["fuel_g"].nunique() == 3
    with pytest.raises(InputError, match=r"planetary\.sun_teeth: expected a whole number in \[5, 500\], got 30\.5"):
        hevsim.simulate_batch("prius_jpn", CYCLE, {"planetary.sun_teeth": [30.5]}, dt=DT)
    with pytest.raises(InputError, match="ring_teeth to exceed sun_teeth"):
        hevsim.simulate_batch("prius_jpn", CYCLE, {"planetary.ring_teeth": [20.0]}, dt=DT)


@pytest.mark.parametrize(("vehicle", "overrides", "message"), [
    ("insight2000", {"chassis.rolling_resistance_coefficient": [5e-324]},
     "chassis.rolling_resistance_coefficient: expected 0 or a number of magnitude at least 1e-100, got 5e-324"),
    ("leaf2016", {"battery.soc_max": [0.9215]}, "between soc_min and soc_max (0.05 to 0.9215), got 0.95"),
    ("advisor_small_series", {"battery.soc_initial": [0.1]},
     "simulate_batch: battery.soc_initial: expected a state of charge between soc_min and soc_max (0.2 to 0.95), "
     "got 0.1")])
def test_a_rule_is_reported_as_the_schema_states_it(vehicle, overrides, message) -> None:
    """A validator's own rule, not the field's range (5e-324 lies inside (0, 0.05]), and one "got"
    (a rule that names the value it found had been given the override's as a second); a rule that
    names its key is named by it once (it had read 'battery.soc_initial: expected battery.soc_initial: ...')."""
    with pytest.raises(InputError) as error:
        hevsim.variant(vehicle, overrides, 0)
    assert str(error.value).endswith(message) and str(error.value).count(", got ") == 1


def test_out_of_range_reports_the_value() -> None:
    with pytest.raises(InputError, match=r"chassis\.mass_kg: expected a value in \(100, 50000\], got 60000\.0"):
        hevsim.simulate_batch("insight2000", CYCLE, {"chassis.mass_kg": [1000.0, 60_000.0]}, dt=DT)


def test_bad_workers() -> None:
    with pytest.raises(InputError, match="workers"):
        hevsim.simulate_batch("insight2000", CYCLE, {"chassis.mass_kg": [1000.0]}, dt=DT, workers=0)


def test_summary_to_dict_is_asdict_without_the_deep_copy() -> None:
    """The batch's rows come from ``Summary.to_dict``: it must give what ``dataclasses.asdict``
    gives, nested behaviour dicts and the optimiser's figures included, and share no dict with
    the summary."""
    summary = hevsim.simulate("insight2000", CYCLE, DT, trace=False, strategy="ecms").summary
    plain = summary.to_dict()
    assert plain == dataclasses.asdict(summary)
    assert plain["behaviour"]["time_share"] is not summary.behaviour.time_share
    assert plain["optimum"] and plain["optimum"] is not summary.optimum
