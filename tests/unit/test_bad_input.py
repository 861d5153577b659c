"""Every bad input is refused with one line naming where it is and what was expected, or
simulated right; never a traceback, never a silently wrong answer (hevsim.errors).

Each case is one a hostile tester found: implausible cycles, files that break the parsers,
vehicle values no car has, and Python calls with the wrong types."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import hevsim
from hevsim.cycles import csv_reader
from hevsim.limits import MAX_DP_GB_VARIABLE, MAX_STEPS_VARIABLE, check_dp_memory

from ..helpers import DELETE, SHIPPED, edit, in_process, spec, write_vehicle


def one_line(error: pytest.ExceptionInfo, *fragments: str) -> None:
    message = str(error.value)
    assert "\n" not in message, message
    for fragment in fragments:
        assert fragment in message, message


def write_cycle(tmp_path: Path, text: str, name: str = "cycle.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# --- cycles -------------------------------------------------------------------------------------

@pytest.mark.parametrize("rows, fragments", [
    ("0,0\n1,1000000\n2,0\n", ("speed_mps (at 1 s)", "speeds up to 150 m/s", "1000000.0")),
    ("0,0\n1,1e16\n2,0\n", ("speeds up to 150 m/s",)),
    ("0,0\n0.001,30\n0.002,0\n", ("accelerations up to 100 m/s²", "are the times in seconds?")),
    ("0,0\n1000000000,0\n", ("steps of 1 s over 1e+09 s", "at most 10,000,000", MAX_STEPS_VARIABLE)),
    ("1700000000,0\n1700000001,30\n1700000001.25,0\n", ("speed_mps (from 1700000001 to 1700000001.25 s)",)),
    ("0,0\n100000,10\n200000,10\n300000,0\n", ("time_s: expected an acceleration of at least 0.02 m/s²",
                                                "not milliseconds?", "0.0001")),
    ("0,0\n300000,10\n600000,0\n", ("got 3.33333e-05",)),  # had read 3.3333333333333335e-05
])
def test_implausible_cycles_are_refused(tmp_path: Path, rows: str, fragments: tuple[str, ...]) -> None:
    """1e6 m/s once reported 60.8 mpg; 1e16 m/s an energy residual of 1e32 J; 1e9 s tried to
    allocate 74 GiB; a log timed in milliseconds had run as a drive a thousand times as long; a
    log in epoch seconds had been told "from 1.7e+09 to 1.7e+09 s"."""
    path = write_cycle(tmp_path, "time_s,speed_mps\n" + rows)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate("thesis", path, trace=False)
    one_line(error, *fragments)


def test_the_step_limit_can_be_raised_and_lowered(tmp_path: Path, monkeypatch) -> None:
    path = write_cycle(tmp_path, "time_s,speed_mps\n0,0\n10,1\n20,0\n")
    monkeypatch.setenv(MAX_STEPS_VARIABLE, "100")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate("thesis", path, 0.1, trace=False)  # 200 steps
    one_line(error, "at most 100")
    monkeypatch.setenv(MAX_STEPS_VARIABLE, "200")
    assert hevsim.simulate("thesis", path, 0.1, trace=False).summary.duration_s == pytest.approx(20.0)
    monkeypatch.setenv(MAX_STEPS_VARIABLE, "lots")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate("thesis", path, 0.5, trace=False)
    one_line(error, MAX_STEPS_VARIABLE, "a whole number of steps")


def test_a_memory_limit_past_any_float_is_no_traceback(monkeypatch) -> None:
    # 400 nines had raised OverflowError (int too large to convert to float) in every DP run
    monkeypatch.setenv(MAX_DP_GB_VARIABLE, "9" * 400)
    check_dp_memory("dp", "steps", 1e15)
    monkeypatch.setenv(MAX_DP_GB_VARIABLE, "1")
    with pytest.raises(hevsim.InputError) as error:
        check_dp_memory("dp", "steps", 2e9)
    one_line(error, "within 1 GB", MAX_DP_GB_VARIABLE)


def test_a_cell_over_the_csv_field_limit_names_its_line(tmp_path: Path) -> None:
    path = write_cycle(tmp_path, 'time_s,speed_mps\n0,0\n1,"' + "1" * 140_000 + '"\n')
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_cycle(path)
    one_line(error, "line 3", "field larger than field limit")
    assert len(str(error.value)) < 300


def test_a_clean_file_is_read_column_wise_not_row_by_row(tmp_path: Path, monkeypatch) -> None:
    """The row-by-row reader (a Python float per cell) only runs to name a bad line."""
    def row_by_row(*args):
        raise AssertionError("read row by row")

    monkeypatch.setattr(csv_reader, "_checked_rows", row_by_row)
    rows = "\n".join(f"{t},{(t % 50) * 0.3:.2f}" for t in range(5000))
    cycle = hevsim.load_cycle(write_cycle(tmp_path, "\ufefftime_s, speed_mps\n" + rows + "\n"))
    assert cycle.time_s.size == 5000 and cycle.speed_mps[49] == pytest.approx(14.7)


def test_a_subnormal_speed_is_zero_not_a_nan_balance() -> None:
    """2.2e-309 m/s once overflowed the distance grid and gave a NaN energy balance."""
    cycle = hevsim.DriveCycle("tiny", [0.0, 1.0, 2.0], [0.0, 2.225073858507203e-309, 0.0])
    summary = hevsim.simulate("insight2000", cycle, 1.0, trace=False).summary
    assert cycle.speed_mps[1] == 0.0 and summary.energy_balance_residual_j == 0.0


def test_a_bev_cannot_be_started_outside_its_window() -> None:
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate("leaf2016", "nycc", soc_initial=0.0)
    one_line(error, "soc_initial: expected a state of charge between 0.05 and 0.95")


@pytest.mark.parametrize("soc", [0.1, 0.85])
def test_the_dp_cannot_be_started_outside_its_grid(tmp_path: Path, soc: float) -> None:
    """The DP's grid is the control window: from 0.1 it had planned from a node off the grid (a
    price of stored charge of -525 g, its plan 106 g against 93 g replayed), from 0.85 it had found
    no control."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate("insight2000", "nycc", soc_initial=soc, strategy="dp")
    one_line(error, "argument: soc_initial: expected a state of charge between 0.2 and 0.8 for strategy dp", f"{soc}")
    path = write_vehicle(tmp_path, edit(spec("insight2000"), "battery.soc_initial", soc))
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate(path, "nycc", strategy="dp")
    one_line(error, f"{path}: battery.soc_initial: expected a state of charge between 0.2 and 0.8 for strategy dp")


@pytest.mark.parametrize("overrides", [{"battery.soc_initial": [0.5, 0.1]}, {"control.soc_low": [0.2, 0.65]}])
def test_a_dp_batch_checks_every_variants_start_before_the_first_runs(overrides: dict) -> None:
    """The second variant's error had come after the first's DP, and named the vehicle file's
    battery.soc_initial (0.6 in the file)."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("insight2000", "nycc", overrides, strategy="dp")
    one_line(error, "simulate_batch: battery.soc_initial: expected a state of charge between", "for strategy dp")


def test_a_battery_the_dp_cannot_model_is_named_before_its_start() -> None:
    """The Volt's constant-efficiency pack, from its file's 0.9 (above its control window), had
    been told its initial SOC, not that the DP cannot model it."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate("volt2016", "nycc", strategy="dp")
    one_line(error, "volt2016.json: battery.model: expected a battery the DP can model")


def test_the_dp_run_of_the_command_line_names_the_files_soc(tmp_path: Path, capsys) -> None:
    """The charge balance gives each run its SOC, which had been named --soc-initial."""
    path = write_vehicle(tmp_path, edit(spec("insight2000"), "battery.soc_initial", 0.1))
    code, _, err = in_process(["run", "--vehicle", str(path), "--cycle", "nycc", "--strategy", "dp"], capsys)
    assert code == 2 and err == f"hevsim: error: {path}: battery.soc_initial: expected a state of charge between " \
        "0.2 and 0.8 for strategy dp (its grid is the control window, control.soc_low to soc_high), got 0.1\n"


@pytest.mark.parametrize("rows, fragment", [
    ("0,0\n1,2\n1,3\n", "time_s (line 4): expected a time after 1 s"),
    ("0,0\n\n1,nan\n", "speed_mps (line 4): expected a finite number"),
    ("0,0\n1,\n", "speed_mps (line 3): expected a number"),
    ("0,0\n1,2,3\n", "line 3: expected 2 values like the header"),
    # every row one value longer: pandas had taken the times as its index, the speeds as times
    ("100,0,0\n101,1,0.5\n", "line 2: expected 2 values like the header"),
    ("0,0\n1,1_000\n", "speed_mps (line 3): expected a number, got '1_000'"),  # Python's grouping, no CSV's
    ("0,0\n1,\u0661\n", "speed_mps (line 3): expected a number"),  # an Arabic-Indic one, read as 1
])
def test_a_bad_value_is_named_by_its_line(tmp_path: Path, rows: str, fragment: str) -> None:
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_cycle(write_cycle(tmp_path, "time_s,speed_mps\n" + rows))
    one_line(error, fragment)


@pytest.mark.parametrize("cycle, fragment", [
    (pd.DataFrame({"time_s": [0, 1], "speed_mps": [0, 1]}), "cycle: expected a DriveCycle, a shipped cycle's name"),
    (np.array([0.0, 1.0]), "got 'ndarray'"),
    (42, "got 'int'"),
])
def test_a_cycle_of_the_wrong_type(cycle, fragment: str) -> None:
    """A DataFrame once printed itself into a four-line error."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate("thesis", cycle)
    one_line(error, "argument: ", fragment)


@pytest.mark.parametrize("time, speed, fragment", [
    (pd.DataFrame({"t": [0, 1]}), [0, 1], "time_s: expected a 1-D sequence of numbers, got 'DataFrame'"),
    (["0", "1"], [0, 1], "time_s: expected a 1-D sequence of numbers"),
    ([0, 1], [0, None], "speed_mps: expected a 1-D sequence of numbers"),
    ([[0, 1], [2, 3]], [0, 1], "time_s: expected a 1-D array of at least two times"),
    ([0, [1, 2]], [0, 1], "time_s: expected a 1-D sequence of numbers, got 'list'"),  # had raised NumPy's ValueError
    ([0, 1], [[0], [1, 2]], "speed_mps: expected a 1-D sequence of numbers, got 'list'"),
    # the value under the mask had been driven as if it were data
    ([0, 1, 2], np.ma.masked_array([0.0, 99.0, 0.0], [0, 1, 0]), "speed_mps: expected numbers with none missing"),
])
def test_a_drive_cycle_of_the_wrong_shape_or_type(time, speed, fragment: str) -> None:
    with pytest.raises(hevsim.InputError) as error:
        hevsim.DriveCycle("mine", time, speed)
    one_line(error, "mine: ", fragment)


@pytest.mark.parametrize("name, source, fragment", [
    (3, "", "DriveCycle: name: expected a str, got 'int'"),
    ("mine", 3, "DriveCycle: source: expected a str or a path (the file it was read from), got 'int'"),
])
def test_a_drive_cycle_named_by_what_is_not_text(name, source, fragment: str) -> None:
    """A source of 3 had been taken, and its errors had named the cycle 3."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.DriveCycle(name, [0.0, 1.0], [0.0, 1.0], source=source)
    one_line(error, fragment)


def test_a_drive_cycle_from_a_path_names_it_as_text(tmp_path: Path) -> None:
    assert hevsim.DriveCycle("mine", [0.0, 1.0], [0.0, 1.0], source=tmp_path / "mine.csv").origin == \
        str(tmp_path / "mine.csv")


# --- vehicle files ------------------------------------------------------------------------------

def test_json_nested_200000_deep(tmp_path: Path) -> None:
    path = write_vehicle(tmp_path, "[" * 200_000 + "]" * 200_000)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(path)
    one_line(error, str(path), "nested a few levels deep")


def test_a_key_given_twice_is_refused(tmp_path: Path) -> None:
    """JSON's parser keeps the last: -5 kg, then 1000 kg, ran as 1000 kg; the other order was refused."""
    text = json.dumps(spec("insight2000"), indent=2).replace('"mass_kg": 1000.0', '"mass_kg": -5, "mass_kg": 1000.0')
    assert text.count('"mass_kg"') == 2
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, text))
    one_line(error, "mass_kg", "each key once in its object")


def test_a_number_of_thousands_of_digits_is_refused(tmp_path: Path) -> None:
    """Past Python's 4,300-digit limit for reading an integer, the parser raised a traceback."""
    text = json.dumps(spec("insight2000"), indent=2).replace('"mass_kg": 1000.0', '"mass_kg": 1' + "0" * 4400)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, text))
    one_line(error, "car.json", "numbers of a few digits")


def test_a_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    """As for cycle CSVs, which spreadsheets write with one."""
    path = tmp_path / "bom.json"
    path.write_text("\ufeff" + json.dumps(spec("thesis")), encoding="utf-8")
    assert hevsim.load_vehicle(path).kind == "ima_parallel"


def test_a_table_with_a_space_after_each_comma_is_read_as_a_cycle_is(tmp_path: Path) -> None:
    """Its columns had been ' speed_rad_s' and so on: 'expected a column named 'speed_rad_s''."""
    text = (SHIPPED / "data" / "insight_engine_fuel_map.csv").read_text(encoding="utf-8")
    (tmp_path / "fuel.csv").write_text(text.replace(",", ", "), encoding="utf-8")
    edited = hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec("insight2000"), "engine.fuel_map_file", "fuel.csv")))
    np.testing.assert_array_equal(edited.maps.fuel_rate_g_s, hevsim.load_vehicle("insight2000").maps.fuel_rate_g_s)


def test_vehicle_names_in_any_case_as_cycle_names() -> None:
    assert hevsim.load_vehicle("Insight2000") is hevsim.load_vehicle("insight2000")
    assert hevsim.load_cycle("UDDS") is hevsim.load_cycle("udds")


def test_an_edited_copy_is_named_by_its_file(tmp_path: Path) -> None:
    """A copy of insight2000 with another mass must not report itself as insight2000."""
    path = write_vehicle(tmp_path, edit(spec("insight2000"), "chassis.mass_kg", 1100.0), "heavy_insight.json")
    assert hevsim.load_vehicle(path).name == "heavy_insight"
    assert hevsim.load_vehicle("insight2000").name == "insight2000"
    renamed = write_vehicle(tmp_path, edit(spec("insight2000"), "name", "my own car"), "x.json")
    assert hevsim.load_vehicle(renamed).name == "my own car"


def test_a_table_name_too_long_for_the_file_system(tmp_path: Path) -> None:
    raw = edit(spec("insight2000"), "battery.table_file", "b" * 300 + ".csv")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, raw))
    one_line(error, "battery.table_file", "a table file name the file system accepts")


def test_a_gearbox_map_with_a_gear_without_valid_cells(tmp_path: Path) -> None:
    """Cells at exactly 0 or 1 are placeholders; a gear with nothing else cannot be built."""
    table = pd.read_csv(SHIPPED / "data" / "insight_transmission_efficiency_map.csv")
    table.loc[table["gear"] == 2, "efficiency"] = 1.0
    table.to_csv(tmp_path / "gearbox.csv", index=False)
    raw = edit(spec("insight2000"), "transmission.efficiency_map_file", "gearbox.csv")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, raw))
    one_line(error, "gearbox.csv", "efficiency (gear 2)", "strictly between 0 and 1")


def with_fuel_map(tmp_path: Path, change) -> Path:
    """insight2000 with its fuel map edited by ``change(table)`` (in place, or returned)."""
    table = pd.read_csv(SHIPPED / "data" / "insight_engine_fuel_map.csv")
    changed = change(table)
    table = table if changed is None else changed
    table.to_csv(tmp_path / "fuel.csv", index=False)
    return write_vehicle(tmp_path, edit(spec("insight2000"), "engine.fuel_map_file", "fuel.csv"))


@pytest.mark.parametrize("fuel_g_s, fragment", [
    (0.0, "some fuel burnt where the engine gives torque"),  # had raised a traceback in --compare-optimal
    (1e-4, "brake efficiency T·ω/(ṁ·LHV) is at most 60%"),  # had run an engine 13,398 times too good
    (100.0, "best brake efficiency T·ω/(ṁ·LHV) is at least 10%"),  # a wrong unit had run at 0.4 %
])
def test_a_fuel_map_no_engine_could_have(tmp_path: Path, fuel_g_s: float, fragment: str) -> None:
    path = with_fuel_map(tmp_path, lambda table: table.__setitem__("fuel_rate_g_s", fuel_g_s))
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(path)
    one_line(error, "fuel.csv", "fuel_rate_g_s", fragment)


def test_a_fuel_map_short_of_full_load_is_refused(tmp_path: Path) -> None:
    """Above its last torque a look-up extends the map's last two columns, unbounded: a map of
    7.6 and 15.2 N·m had run the Insight at 191 % brake efficiency over US06 (318 mpg)."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(with_fuel_map(tmp_path, lambda table: table[table["torque_Nm"] <= 50.0]))
    one_line(error, "fuel.csv", "torque_Nm", "torques up to the full-load curve's 90.83981 N·m", "got 45.4199")


def test_gear_ratios_out_of_order_are_refused(tmp_path: Path) -> None:
    """[3.46, 1.75, 0.86, 1.1, 0.71] had run, the schedule shifting up into a higher ratio."""
    ratios = spec("insight2000")["transmission"]["gear_ratios"]
    ratios[2], ratios[3] = ratios[3], ratios[2]
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec("insight2000"), "transmission.gear_ratios", ratios)))
    one_line(error, "car.json: transmission", "expected gear_ratios to decrease from first gear to top")


@pytest.mark.parametrize("vehicle, key, table, scale, fragment", [
    ("fusion2012", "engine.efficiency_file", "fastsim_fusion2012_engine_efficiency.csv", 0.01, "at least 10%"),
    ("leaf2016", "machine.efficiency_file", "fastsim_leaf2016_motor_efficiency.csv", 0.3, "at least 50%"),
])
def test_an_efficiency_curve_no_part_could_have(tmp_path: Path, vehicle: str, key: str, table: str, scale: float,
                                                fragment: str) -> None:
    """A curve scaled by 0.01 (per cent read as a fraction's hundredth) had run the Fusion at 686 L/100 km."""
    curve = pd.read_csv(SHIPPED / "data" / table)
    curve["efficiency"] *= scale
    curve.to_csv(tmp_path / "curve.csv", index=False)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec(vehicle), key, "curve.csv")))
    one_line(error, "curve.csv", "efficiency", fragment)


@pytest.mark.parametrize("vehicle, path, value", [
    ("advisor_small_series", "engine.max_speed_rad_s", 300.0), ("prius_jpn", "engine.idle_speed_rad_s", 110.0),
    ("prius_jpn", "engine.max_speed_rad_s", 400.0)])
def test_a_batch_cannot_vary_what_shapes_a_loaded_table(vehicle: str, path: str, value: float) -> None:
    """The engine's best-efficiency line is drawn when the vehicle is loaded: a series engine
    governed at 300 rad/s in a batch had fired up to 572 along the old line (4.7 g on US06, its
    vehicle file 298 g)."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.variant(vehicle, {path: [value]}, 0)
    one_line(error, path, "not one that shapes the tables made when it is loaded")


def test_a_batch_cannot_vary_a_gearbox_efficiency_made_into_its_loss_map(tmp_path: Path) -> None:
    """A manual gearbox's constant efficiency becomes its loss map at load: a batch of the small
    conventional car at 0.9 and 0.8 had run both at the file's (532.8 g on HWFET, where its file
    at 0.8 burns 560.0 g). The lumped drivetrain, which reads it as a value, may vary it."""
    data = edit(spec("advisor_small_conventional"), "transmission.efficiency_map_file", DELETE)
    path = write_vehicle(tmp_path, edit(data, "transmission.efficiency", 0.9))
    with pytest.raises(hevsim.InputError) as error:
        hevsim.variant(path, {"transmission.efficiency": [0.8]}, 0)
    one_line(error, "transmission.efficiency", "not one that shapes the tables made when it is loaded")
    assert hevsim.variant("fusion2012", {"transmission.efficiency": [0.8]}, 0).parameters is not None


def test_a_map_point_given_twice_is_refused(tmp_path: Path) -> None:
    """Which of its two fuel rates was meant cannot be told (the first had been taken)."""
    def repeat_first(table: pd.DataFrame) -> None:
        table.loc[len(table)] = table.iloc[0] * [1.0, 1.0, 1.0, 2.0]  # its fuel rate doubled
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(with_fuel_map(tmp_path, repeat_first))
    one_line(error, "fuel.csv", "(speed_rad_s, torque_Nm)", "each grid point once")


def test_a_table_with_rows_longer_than_its_header_is_refused(tmp_path: Path) -> None:
    """pandas had taken each row's first value as its index and shifted the rest under the header."""
    text = (SHIPPED / "data" / "insight_engine_fuel_map.csv").read_text().splitlines()
    (tmp_path / "fuel.csv").write_text("\n".join([text[0], *(f"0,{row}" for row in text[1:])]) + "\n")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec("insight2000"), "engine.fuel_map_file", "fuel.csv")))
    one_line(error, "fuel.csv", "as many values on each row as the header has columns")


def test_a_gearbox_map_of_fractional_gears_is_refused(tmp_path: Path) -> None:
    table = pd.read_csv(SHIPPED / "data" / "insight_transmission_efficiency_map.csv")
    table["gear"] += 0.5
    table.to_csv(tmp_path / "gearbox.csv", index=False)
    raw = edit(spec("insight2000"), "transmission.efficiency_map_file", "gearbox.csv")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, raw))
    one_line(error, "gearbox.csv", "gear", "whole numbers", "1.5")


def test_a_table_value_past_its_units_range(tmp_path: Path) -> None:
    table = pd.read_csv(SHIPPED / "data" / "insight_engine_torque_limits.csv")
    table.loc[3, "speed_rad_s"] = 1e9
    table.to_csv(tmp_path / "torque.csv", index=False)
    raw = edit(spec("insight2000"), "engine.torque_curves_file", "torque.csv")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, raw))
    one_line(error, "torque.csv: speed_rad_s: expected a speed from -3000 to 3000", "1000000000.0")


@pytest.mark.parametrize("key, shipped", [("engine.torque_curves_file", "insight_engine_torque_limits.csv"),
                                           ("motor.efficiency_map_file", "insight_motor_efficiency_map.csv")])
def test_a_speed_in_rpm_unlike_the_one_in_rad_s_beside_it_is_refused(tmp_path: Path, key: str, shipped: str) -> None:
    """The model reads speed_rad_s: a speed edited in rpm alone had run on the old one without a word."""
    table = pd.read_csv(SHIPPED / "data" / shipped)
    table.loc[3, "speed_rpm"] = 2 * table.loc[3, "speed_rpm"] + 100
    table.to_csv(tmp_path / "table.csv", index=False)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec("insight2000"), key, "table.csv")))
    one_line(error, "table.csv: speed_rpm (line 5): expected the speed of speed_rad_s beside it", "edit both")
    table.loc[3, "speed_rpm"] = round(table.loc[3, "speed_rad_s"] * 30 / math.pi)  # to whole rpm: the same speed
    table.to_csv(tmp_path / "table.csv", index=False)
    hevsim.load_vehicle(tmp_path / "car.json")
    # nor by a header in other capitals: Speed_RPM edited alone had been ignored as speed_rpm had been
    table.loc[3, "speed_rpm"] += 500
    table.rename(columns={"speed_rpm": "Speed_RPM"}).to_csv(tmp_path / "table.csv", index=False)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(tmp_path / "car.json")
    one_line(error, "table.csv: Speed_RPM (line 5): expected the speed of speed_rad_s beside it")


@pytest.mark.parametrize("key, shipped, column", [
    ("engine.torque_curves_file", "prius_jpn_engine_torque_limits.csv", "max_torque_lbft_as_in_source"),
    ("engine.fuel_map_file", "prius_jpn_engine_fuel_map.csv", "torque_lbft_as_in_source")])
def test_a_torque_in_lbft_unlike_the_one_in_nm_beside_it_is_refused(tmp_path: Path, key: str, shipped: str,
                                                                    column: str) -> None:
    """The model reads the N·m column: prius_jpn's torque curve raised by a tenth in lb·ft, the unit
    of its source, had run on the old curve without a word."""
    table = pd.read_csv(SHIPPED / "data" / shipped)
    table.loc[3, column] *= 1.1
    table.to_csv(tmp_path / "table.csv", index=False)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec("prius_jpn"), key, "table.csv")))
    one_line(error, f"table.csv: {column} (line 5): expected the torque of ", "edit both")
    table.loc[3, column] = round(table.loc[3, column] / 1.1, 1)  # to a tenth of a lb·ft, as the source: the same
    table.to_csv(tmp_path / "table.csv", index=False)
    hevsim.load_vehicle(tmp_path / "car.json")


@pytest.mark.parametrize("vehicle, shipped, column", [
    ("advisor_small_conventional", "advisor_si41_engine_fuel_map.csv", "bsfc_g_per_kWh_as_in_source"),
    ("prius_jpn", "prius_jpn_engine_fuel_map.csv", "bsfc_g_per_kWh_derived")])
def test_a_fuel_map_edited_in_g_per_kwh_alone_is_refused(tmp_path: Path, vehicle: str, shipped: str,
                                                         column: str) -> None:
    """The model reads fuel_rate_g_s: the Geo map's specific fuel consumption, the unit its source
    gives, cut by a fifth had run on the old fuel without a word (533.9 g on UDDS either way)."""
    table = pd.read_csv(SHIPPED / "data" / shipped)
    table.loc[0, column] *= 0.8
    table.to_csv(tmp_path / "table.csv", index=False)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec(vehicle), "engine.fuel_map_file", "table.csv")))
    one_line(error, f"table.csv: {column} (line 2): expected the fuel rate of fuel_rate_g_s beside it", "edit both")
    table.loc[0, column] = round(table.loc[0, column] / 0.8)  # to whole g/kWh: the same fuel
    table.to_csv(tmp_path / "table.csv", index=False)
    hevsim.load_vehicle(tmp_path / "car.json")


@pytest.mark.parametrize("column", ["r_discharge_module_ohm", "r_charge_module_ohm"])
def test_a_battery_resistance_in_milliohms_is_refused(tmp_path: Path, column: str) -> None:
    """The Insight's module resistances in mΩ under an ohm column had run: 0.2 A into a short
    circuit, 94 % of the charge drawn lost as heat, 69 mpg on UDDS against 77."""
    table = pd.read_csv(SHIPPED / "data" / "insight_battery_module.csv")
    table[column] *= 1000.0
    table.to_csv(tmp_path / "battery.csv", index=False)
    raw = edit(spec("insight2000"), "battery.table_file", "battery.csv")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, raw))
    one_line(error, f"battery.csv: {column}: expected resistances at which a module's short-circuit current Voc/R is "
             "at least 10 A (ohms, not milliohms?), got ")


@pytest.mark.parametrize("vehicle, key, value, fragment", [
    ("insight2000", "battery.capacity_ah", 0.001, "greater than or equal to 0.05"),
    ("insight2000", "battery.capacity_ah", 5e-324, "greater than or equal to 0.05"),
    ("thesis", "battery.capacity_ah", 0.01, "greater than or equal to 0.05"),
    ("leaf2016", "battery.capacity_kwh", 0.05, "greater than or equal to 0.1"),
    ("insight2000", "chassis.mass_kg", 5.0, "greater than 100"),
    ("insight2000", "battery.coulombic_efficiency", 1.5, "less than or equal to 1"),
    ("insight2000", "motor.rotor_inertia_kg_m2", 136.0, "less than or equal to 0.1"),  # drove the SOC below 0
    ("insight2000", "engine.inertia_kg_m2", 6e300, "less than or equal to 5"),
    ("advisor_small_conventional", "transmission.upshift_speeds_kmh", [1.2e-322, 40.0, 64.0, 75.0],
     "greater than or equal to 1"),  # gave infinite fuel
    ("leaf2016", "battery.soc_initial", 0.0, "a state of charge between soc_min and soc_max"),
    # a strategy's thresholds had no upper bound: 1e300 was accepted
    ("insight2000", "control.engine_off_below_speed_mps", 1e300, "less than or equal to 150"),
    ("insight2000", "control.charge_torque_per_soc_nm", 1e300, "less than or equal to 100000"),
    ("prius_jpn", "control.engine_off_below_power_w", 1e300, "less than or equal to 2000000"),
    # results were reported under no name, or one that broke the summary's lines
    ("insight2000", "name", " ", "name: expected a name of one line that is not blank"),
    ("leaf2016", "name", "my\nleaf", "name: expected a name of one line that is not blank"),
])
def test_implausible_vehicle_values(tmp_path: Path, vehicle: str, key: str, value: float, fragment: str) -> None:
    """capacity_ah = 0.001 once swung the SOC from -0.37 to 1.79; 5e-324 gave NaN summaries."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec(vehicle), key, value)))
    one_line(error, key, fragment, repr(value[0] if isinstance(value, list) else value))


@pytest.mark.parametrize("vehicle, fragment", [
    ("insight2000", "max_speed_rad_s (the governed speed) to exceed launch_speed_rad_s"),
    ("prius_jpn", "max_speed_rad_s (the governed speed) to exceed idle_speed_rad_s"),
    ("advisor_small_series", "max_speed_rad_s (the governed speed) to exceed crank_speed_rad_s"),
])
def test_an_engine_governed_below_its_idle_is_refused(tmp_path: Path, vehicle: str, fragment: str) -> None:
    """A governed speed of 200 rad/s below an idle of 290 had been accepted: NaN fuel economies."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec(vehicle), "engine.max_speed_rad_s", 101.0)))
    one_line(error, "car.json: engine", fragment)


@pytest.mark.parametrize("vehicle, key, value, line", [
    # the field had been the strategy's tag, no key of the file: "control.honda_ima"
    ("insight2000", "control.soc_low", 0.9, "car.json: control: expected soc_high to exceed soc_low"),
    ("advisor_small_conventional", "transmission.upshift_speeds_kmh", [20.0, 40.0],
     "car.json: transmission: expected upshift_speeds_kmh to give one speed per gear change, 4 for 5 gear_ratios "
     "(it gives 2)"),
])
def test_a_rule_between_keys_names_their_component(tmp_path: Path, vehicle: str, key: str, value: object,
                                                   line: str) -> None:
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec(vehicle), key, value)))
    assert str(error.value).endswith(line)


def test_a_planetary_with_no_room_for_its_planets_is_refused(tmp_path: Path) -> None:
    """A ring of 31 teeth around prius_jpn's sun of 30 leaves the planets between them half a tooth
    each: it had run, 55.4 mpg on UDDS against 58.7."""
    for ring in (31, 39):
        with pytest.raises(hevsim.InputError) as error:
            hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec("prius_jpn"), "planetary.ring_teeth", ring)))
        one_line(error, "car.json: planetary.ring_teeth: expected at least sun_teeth + 10", f"got {ring}")
    with pytest.raises(hevsim.InputError) as error:  # nor may a batch
        hevsim.variant("prius_jpn", {"planetary.ring_teeth": [31]}, 0)
    one_line(error, "planetary.ring_teeth: expected at least sun_teeth + 10")
    hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec("prius_jpn"), "planetary.ring_teeth", 40)))


# --- the Python API -----------------------------------------------------------------------------

@pytest.mark.parametrize("keywords, fragment", [
    ({"dt": "0.1"}, "argument: dt: expected a time step between 0.001 and 1 s (a number), got '0.1'"),
    ({"dt": np.array([0.1, 0.2])}, "argument: dt: expected a time step between 0.001 and 1 s (a number), "
                                   "got 'ndarray of shape (2,)'"),
    ({"dt": np.float64("nan")}, "expected a time step between 0.001 and 1 s (a number), got nan"),  # not np.float64(nan)
    ({"dt": True}, "argument: dt: expected a time step"),
    ({"dt": float("nan")}, "argument: dt: expected a time step"),
    ({"soc_initial": "0.5"}, "argument: soc_initial: expected a state of charge between 0 and 1"),
    ({"ambient_c": [20.0]}, "argument: ambient_c: expected an ambient temperature"),
    ({"trace": "yes"}, "argument: trace: expected True or False"),
    # an array had raised numpy's ValueError (its == with a name has no single truth value)
    ({"strategy": np.array(["dp", "ecms"])}, "argument: strategy: expected the vehicle's own"),
    ({"strategy": ["dp"]}, "argument: strategy: expected the vehicle's own (thesis_rules) or one of dp, ecms, "
                           "ecms_tuned, got 'list'"),
])
def test_simulate_refuses_wrong_types(keywords: dict, fragment: str) -> None:
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate("thesis", "nycc", **keywords)
    one_line(error, fragment)


def test_a_number_in_a_numpy_scalar_or_0d_array_is_that_number() -> None:
    """``np.array(0.6)`` (what a NumPy reduction gives) had been refused as 'got ndarray'."""
    plain = hevsim.simulate("insight2000", "nycc", 1.0, soc_initial=0.6, trace=False).summary
    for soc in (np.array(0.6), np.float64(0.6), np.array([0.6])[0]):
        wrapped = hevsim.simulate("insight2000", "nycc", np.array(1.0), soc_initial=soc, trace=False).summary
        assert wrapped.fuel_g == plain.fuel_g


@pytest.mark.parametrize("test, keywords, fragment", [
    # had raised functools' TypeError ('the first argument must be callable'), after a run for hwfet_epa
    ("single_cycle", {"cycle": "nycc", "trace_to": 5}, "argument: trace_to: expected a function"),
    ("hwfet_epa", {"trace_to": "trace.csv"}, "argument: trace_to: expected a function"),
    ("ftp75", {"trace_to": 5}, "argument: trace_to: expected a function"),
    # any text is true: warm_up_model="False" had run the test from a cold engine
    ("ftp75", {"warm_up_model": "False"}, "argument: warm_up_model: expected True or False, got 'False'"),
])
def test_the_test_procedures_refuse_wrong_types(test: str, keywords: dict, fragment: str) -> None:
    from hevsim import procedures

    with pytest.raises(hevsim.InputError) as error:
        getattr(procedures, test)("thesis", **keywords)
    one_line(error, fragment)


@pytest.mark.parametrize("overrides, fragment", [
    ({"chassis.mass_kg": ["1000", "1200"]}, "chassis.mass_kg: expected finite numbers"),
    ({"chassis.mass_kg": "1000"}, "chassis.mass_kg: expected finite numbers"),
    ({"chassis.mass_kg": [[1000.0], [1200.0, 1300.0]]}, "got 'list'"),
    ({"chassis.mass_kg": [True, False]}, "chassis.mass_kg: expected finite numbers"),
    ({"chassis.mass_kg": [1000.0, None]}, "chassis.mass_kg: expected finite numbers"),
    ({"chassis.mass_kg": np.ma.masked_array([1000.0, 1100.0], [0, 1])},  # NumPy's copy had run the masked 1100
     "chassis.mass_kg: expected numbers with none missing (no masked values), got '1 masked'"),
    ({"chassis.mass_kg": [*range(1000, 1020), math.inf]}, "got '21 values, among them inf'"),
    ({1: [1000.0]}, "overrides: expected schema paths as text"),
    ({"chassis.mass_kg ": [1000.0]},  # had read 'chassis.mass_kg: expected ... one of chassis.mass_kg, ...'
     "'chassis.mass_kg ': expected a schema path with no spaces in or around it"),
    ([("chassis.mass_kg", 1000.0)], "overrides: expected a dict"),
])
def test_simulate_batch_refuses_wrong_types(overrides, fragment: str) -> None:
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("thesis", "nycc", overrides, dt=1.0)
    one_line(error, "simulate_batch: ", fragment)


def test_a_rev_rate_near_zero_is_refused() -> None:
    """engine.rev_rate_rad_s2 = 1.4e-233 (the schema allowed anything above 0) drove the SOC to -2.5e231."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("insight2000", "nycc", {"engine.rev_rate_rad_s2": 1.4221254203797373e-233}, dt=1.0)
    one_line(error, "engine.rev_rate_rad_s2: expected a value in [10, 10000]")


def test_a_power_split_rev_rate_near_zero_is_refused() -> None:
    """The same on the power split's engine: 5.8e-294 drove prius_jpn's SOC to -1.1e292."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("prius_jpn", "nycc", {"engine.rev_rate_rad_s2": 5.771155121051268e-294}, dt=1.0)
    one_line(error, "engine.rev_rate_rad_s2: expected a value in [10, 10000]")


def test_a_vanishing_threshold_is_refused() -> None:
    """control.regen_min_speed_mph = 2.2e-307 made the fuel NaN; 0 is a threshold, 2.2e-307 an underflow."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("insight2000", "nycc", {"control.regen_min_speed_mph": 2.2250738585072014e-307}, dt=1.0)
    one_line(error, "control.regen_min_speed_mph")
    assert hevsim.simulate_batch("insight2000", "nycc", {"control.regen_min_speed_mph": 0.0}, dt=1.0,
                                 progress=False)["fuel_g"].notna().all()


def test_a_batch_too_large_for_memory_is_refused(monkeypatch) -> None:
    """10⁸ variants had grown to 18 GB before anything ran; a factorial of 10⁹ raised MemoryError."""
    monkeypatch.setenv("HEVSIM_MAX_VARIANTS", "10")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("insight2000", "udds", {"chassis.mass_kg": np.full(11, 1000.0)})
    one_line(error, "simulate_batch: overrides: expected at most 10 variants", "HEVSIM_MAX_VARIANTS", "got 11")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.factorial({"chassis.mass_kg": [900.0, 1000.0, 1100.0], "battery.capacity_ah": [5.0, 6.0, 7.0, 8.0]})
    one_line(error, "factorial: values: expected at most 10 variants", "got 12")


def test_variant_index_must_be_a_whole_number() -> None:
    with pytest.raises(hevsim.InputError) as error:
        hevsim.variant("thesis", {"chassis.mass_kg": [1000.0, 1100.0]}, "1")
    one_line(error, "index: expected a variant from 0 to 1")


# --- the command line ---------------------------------------------------------------------------

def test_version(capsys) -> None:
    code, out, _ = in_process(["--version"], capsys)
    assert code == 0 and out == f"hevsim {hevsim.__version__}\n"


@pytest.mark.parametrize("test", ["hwfet_epa", "ftp75"])
def test_soc_initial_is_honoured_by_the_epa_tests(capsys, test: str) -> None:
    """It was once ignored without a word."""
    code, out, err = in_process(["run", "--vehicle", "insight2000", "--cycle", test, "--dt", "1", "--format", "json",
                                 "--soc-initial", "0.45"], capsys)
    assert code == 0, err
    first = json.loads(out) if test == "hwfet_epa" else json.loads(out)["phases"][0]
    if test == "hwfet_epa":  # the measured run starts where the preconditioning run, from 0.45, ended
        warm_up = hevsim.simulate("insight2000", "hwfet", 1.0, soc_initial=0.45, trace=False,
                                  engine_temperature_c=25.0).summary
        assert first["soc_start"] == pytest.approx(warm_up.soc_end, abs=1e-12)
    else:
        assert first["soc_start"] == 0.45


def test_soc_initial_is_honoured_by_compare_optimal(capsys) -> None:
    """Every strategy had started from the vehicle file's 0.6, the option ignored without a word."""
    code, out, err = in_process(["run", "--vehicle", "insight2000", "--cycle", "nycc", "--compare-optimal",
                                 "--soc-initial", "0.45", "--format", "json"], capsys)
    assert code == 0, err
    rows = json.loads(out)
    assert [row["strategy"] for row in rows] == ["honda_ima", "ecms", "ecms_tuned", "dp"]
    assert all(row["soc_start"] == 0.45 for row in rows)


@pytest.mark.parametrize("test", ["ftp75", "hwfet_epa"])
def test_a_fuel_economy_test_of_a_bev_names_its_kind(test: str) -> None:
    """From Python the error had named the field ``--cycle``, an option of the command line only."""
    from hevsim import procedures

    with pytest.raises(hevsim.InputError) as error:
        getattr(procedures, test)("leaf2016")
    one_line(error, f"leaf2016.json: powertrain.kind: expected a vehicle with an engine for {test}, a fuel-economy "
                    "test", "got 'bev'")


@pytest.mark.parametrize("vehicle, keyword, fragment", [
    ("leaf2016", "engine_temperature_c", "leaf2016.json: engine_temperature_c: expected no engine_temperature_c: "
                                         "this vehicle has no engine, got -7.0"),
    ("prius_jpn", "engine_temperature_c", "prius_jpn.json: engine_temperature_c: expected no engine_temperature_c: "
                                          "this vehicle's engine has no warm-up model (a power_split powertrain"),
    ("advisor_small_series", "ambient_c", "advisor_small_series.json: ambient_c: expected no ambient_c: this "
                                          "vehicle's engine has no warm-up model (a series powertrain has none"),
    ("thesis", "engine_temperature_c", "thesis.json: engine_temperature_c: expected no engine_temperature_c: this "
                                       "vehicle's engine has no warm-up model (its file gives no engine.thermal"),
    ("thesis", "ambient_c", "thesis.json: ambient_c: expected no ambient_c:"),
])
def test_a_cold_start_of_an_engine_without_a_warm_up_model_is_refused(vehicle: str, keyword: str,
                                                                        fragment: str) -> None:
    """It had run warm without a word: a cold start asked of an always-warm engine."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate(vehicle, "nycc", trace=False, **{keyword: -7.0})
    one_line(error, fragment)


def test_a_cold_start_with_the_warm_up_model_switched_off_is_refused() -> None:
    from hevsim.procedures import has_warm_up_model, with_parameter

    warm = with_parameter(hevsim.load_vehicle("insight2000"), "thermal_model", 0.0)
    assert not has_warm_up_model(warm)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate(warm, "nycc", trace=False, engine_temperature_c=-7.0)
    one_line(error, "engine_temperature_c: expected no engine_temperature_c: this vehicle's engine warm-up model is "
                    "switched off")
    cold = hevsim.simulate("insight2000", "nycc", trace=False, engine_temperature_c=-7.0, ambient_c=-7.0).summary
    assert cold.engine_temperature_start_c == -7.0


@pytest.mark.parametrize("vehicle", ["thesis", "advisor_small_series"])
def test_the_epa_tests_of_an_always_warm_engine_still_run(vehicle: str) -> None:
    """The procedures pass an engine temperature only to an engine with a warm-up model."""
    from hevsim import procedures

    assert math.isfinite(procedures.ftp75(vehicle, trace=False).fuel_l_per_100km_soc_corrected)
    assert math.isfinite(procedures.hwfet_epa(vehicle, trace=False).fuel_l_per_100km_soc_corrected)


def test_soc_initial_on_a_car_without_a_battery_is_refused(capsys) -> None:
    code, _, err = in_process(["run", "--vehicle", "fusion2012", "--cycle", "ftp75", "--soc-initial", "0.5"], capsys)
    assert code == 2 and err.endswith("\n") and len(err.splitlines()) == 1
    assert "soc_initial: expected no initial SOC: this vehicle has no traction battery" in err


@pytest.mark.parametrize("args, fragment", [
    # --compare-optimal runs every strategy: a --strategy beside it had been ignored without a word
    (["run", "--vehicle", "insight2000", "--cycle", "udds", "--strategy", "dp", "--compare-optimal"],
     "--strategy: expected no --strategy with --compare-optimal"),
    # nor does it write a trace or a plot: both had been ignored, the run ending with status 0
    (["run", "--vehicle", "insight2000", "--cycle", "nycc", "--compare-optimal", "--trace", "{tmp}/co.csv"],
     "--trace: expected no --trace with --compare-optimal, which keeps no trace"),
    (["run", "--vehicle", "insight2000", "--cycle", "nycc", "--compare-optimal", "--plot", "{tmp}/co.png"],
     "--plot: expected no --plot with --compare-optimal, which draws no plot"),
    (["vehicles", "--show", "{tmp}/notes.txt"], "notes.txt: line 1: expected valid JSON"),  # had printed it
    (["vehicles", "--show", ""], "--show: expected a shipped vehicle's name (one of"),  # had listed the vehicles
])
def test_conflicting_or_wrong_command_line_arguments(tmp_path: Path, capsys, args: list[str], fragment: str) -> None:
    (tmp_path / "notes.txt").write_text("not a vehicle\n")
    code, out, err = in_process([arg.replace("{tmp}", str(tmp_path)) for arg in args], capsys)
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert fragment in err


def test_figures_per_distance_of_a_car_that_did_not_move_read_n_a(tmp_path: Path, capsys) -> None:
    path = write_cycle(tmp_path, "time_s,speed_mps\n0,0\n1,0\n2,0\n")
    code, out, err = in_process(["run", "--vehicle", "insight2000", "--cycle", str(path)], capsys)
    assert code == 0, err
    assert "n/a L/100 km, n/a mpg (US)" in out and "nan" not in out


def test_a_batch_is_held_to_the_rules_between_a_vehicles_parts() -> None:
    """battery.soc_min = 0.5 above the Volt's control.soc_low had run (SOC 0.9 → 0.833); variant()
    of it raised pydantic's own many-line error."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("volt2016", "udds", {"battery.soc_min": [0.1, 0.5]})
    one_line(error, "simulate_batch: variant 1: battery.soc_min: expected control.soc_low and soc_high to lie inside")


def test_a_batch_checks_each_pair_varied_together() -> None:
    """Neither sweep's ends break soc_min < soc_low, the pair in the middle does: it had run."""
    overrides = {"battery.soc_min": [0.10, 0.30, 0.35], "control.soc_low": [0.20, 0.25, 0.40]}
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("advisor_small_series", "nycc", overrides)
    one_line(error, "simulate_batch: variant 1: battery.soc_min and control.soc_low: expected", "got [0.3, 0.25]")


def test_a_variant_of_whole_numbers_is_a_vehicle() -> None:
    """variant() had refused the power split's tooth counts, even at their own values (30.0 is no int)."""
    vehicle = hevsim.variant("prius_jpn", {"planetary.sun_teeth": [30], "planetary.ring_teeth": [78]}, 0)
    assert (vehicle.spec.planetary.sun_teeth, vehicle.spec.planetary.ring_teeth) == (30, 78)


def test_an_optional_values_range_is_named() -> None:
    """The Leaf's machine.max_torque_nm (optional) had been said to take "a value in (-inf, inf)"."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("leaf2016", "udds", {"machine.max_torque_nm": [-5.0]})
    one_line(error, "machine.max_torque_nm: expected a value in (1, 100000], got -5.0")


def test_a_batch_cannot_make_an_engine_better_than_any() -> None:
    """A fuel map gives grams: at 10,000.00005 J/g the Insight's engine had converted 168 % of its fuel's heat."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("insight2000", "nycc", {"engine.fuel_lhv_j_per_g": [42600.0, 15000.0]})
    one_line(error, "engine.fuel_lhv_j_per_g: expected at least", "brake efficiency above 60%", "got 15000.0")


def test_a_speed_the_car_never_reaches_reads_not_reached(capsys) -> None:
    """A 50-tonne Leaf's 0-60 mph had printed "nan s", and its published figure "+nan %"."""
    code, out, err = in_process(["perf", "--vehicle", "leaf2016", "--set", "chassis.mass_kg=50000"], capsys)
    assert code == 0, err
    assert "0-60 mph                        not reached" in out and "the model does not reach it" in out
    assert "nan" not in out


def test_belt_driven_accessories_beyond_the_engine_at_idle_are_refused(tmp_path: Path) -> None:
    """20 kW on the belt had the Insight's idling engine give 228 N·m, where its curve gives 80,
    and put the conventional car's energy balance 1.1e-4 of its throughput out."""
    raw = edit(spec("insight2000"), "accessory.mechanical_load_w", 20000.0)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, raw))
    one_line(error, "car.json: accessory.mechanical_load_w: expected at most what the engine gives at idle, 7286 W")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("advisor_small_conventional", "nycc", {"accessory.mechanical_load_w": [0.0, 20000.0]})
    one_line(error, "simulate_batch: variant 1: accessory.mechanical_load_w: expected at most", "got 20000.0")


def test_a_pack_beyond_its_own_voltage_limits_is_refused(tmp_path: Path) -> None:
    """A maximum below the pack's open-circuit voltage (the Prius's reaches 312.3 V at its soc_max
    of 0.8) would have the pack take no charge there; a minimum above it, give none."""
    raw = edit(spec("prius_jpn"), "battery.max_voltage_v", 300.0)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, raw))
    one_line(error, "car.json: battery.max_voltage_v: expected at least the pack's open-circuit voltage over its "
             "SOC window, 312.3 V at SOC 0.8, got 300.0")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("insight2000", "nycc", {"battery.min_voltage_v": [120.0, 150.0]})
    one_line(error, "simulate_batch: variant 1: battery.min_voltage_v: expected at most", "144.7 V at SOC 0",
             "got 150.0")


def test_a_file_with_no_line_ends_is_not_read_whole(tmp_path: Path) -> None:
    """/dev/zero was read as one endless line until the memory ran out."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_cycle("/dev/zero")
    one_line(error, "/dev/zero: file: expected a regular CSV file")
    long_line = write_cycle(tmp_path, "time_s,speed_mps\n0,0\n" + "1" * (csv_reader.MAX_LINE_CHARS + 1))
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_cycle(long_line)
    one_line(error, "line 3: expected a row of at most 1,048,576 characters")


@pytest.mark.parametrize("name", ["a" * 300 + ".csv", "a\0.csv", "\ud800.csv"])
def test_a_name_the_file_system_refuses(name: str, capsys) -> None:
    """OSError (name too long), ValueError (NUL) and UnicodeEncodeError (a lone surrogate) had
    come out of the readers as tracebacks."""
    for load in (hevsim.load_cycle, lambda n: hevsim.load_vehicle(n.replace(".csv", ".json"))):
        with pytest.raises(hevsim.InputError) as error:
            load(name)
        one_line(error, "file: expected a path the file system accepts")
    if "\0" not in name:  # (no NUL can reach a command line)
        code, _, err = in_process(["run", "--vehicle", "insight2000", "--cycle", name], capsys)
        assert code == 2 and "expected a path the file system accepts" in err and "Traceback" not in err


def test_a_file_name_that_is_not_utf8_names_its_cycle_and_vehicle_in_text(tmp_path: Path, capsys) -> None:
    """A file name's undecodable byte (b'\\xff', read as a lone surrogate) had made the plot's title
    and the batch's table file fail with a traceback, once the run was done."""
    try:
        cycle = write_cycle(tmp_path, "time_s,speed_mps\n0,0\n5,3\n10,5\n15,0\n20,0\n", os.fsdecode(b"\xff.csv"))
    except (OSError, UnicodeError):
        pytest.skip("the file system takes no such name")
    vehicle = tmp_path / os.fsdecode(b"my\xffcar.json")
    vehicle.write_text((SHIPPED / "insight2000.json").read_text(encoding="utf-8"), encoding="utf-8")
    assert hevsim.load_cycle(cycle).name == "\\xff"
    assert hevsim.load_vehicle(vehicle).name == "my\\xffcar"
    code, _, err = in_process(["run", "--vehicle", str(vehicle), "--cycle", str(cycle), "--plot",
                               str(tmp_path / "run.png")], capsys)
    assert code == 0, err
    code, _, err = in_process(["batch", "--vehicle", "insight2000", "--cycle", str(cycle), "--vary",
                               "chassis.mass_kg=900,1000", "--out", str(tmp_path / "table.csv")], capsys)
    assert code == 0, err
    assert pd.read_csv(tmp_path / "table.csv")["cycle"].tolist() == ["\\xff", "\\xff"]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_a_full_standard_output_is_one_line_not_a_traceback() -> None:
    import subprocess
    import sys

    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "hevsim", "cycles"], stdout=full, stderr=subprocess.PIPE,
                              text=True, check=False)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert done.stderr.strip() == "hevsim: error: standard output: expected a writable output (No space left on device)"


def test_a_path_set_twice_is_refused(capsys) -> None:
    """The last of two had run without a word."""
    code, _, err = in_process(["run", "--vehicle", "insight2000", "--cycle", "nycc", "--set", "chassis.mass_kg=5000",
                               "--set", "chassis.mass_kg=900"], capsys)
    assert code == 2 and "--set: expected each path once (chassis.mass_kg is given twice)" in err


def test_gearbox_pages_numbered_other_than_one_to_n_are_refused(tmp_path: Path) -> None:
    """Gears -1..-5 had been sorted and run as the gearbox's five gears reversed."""
    table = pd.read_csv(SHIPPED / "data" / "insight_transmission_efficiency_map.csv")
    table["gear"] = -table["gear"]
    table.to_csv(tmp_path / "gearbox.csv", index=False)
    raw = edit(spec("insight2000"), "transmission.efficiency_map_file", "gearbox.csv")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, raw))
    one_line(error, "gearbox.csv: gear: expected pages numbered 1 to 5, got [-5, -4, -3, -2, -1]")


def test_a_column_given_twice_is_refused(tmp_path: Path) -> None:
    """pandas had read the second 'fuel_rate_g_s' (999 g/s) as 'fuel_rate_g_s.1', and left it unread."""
    table = pd.read_csv(SHIPPED / "data" / "insight_engine_fuel_map.csv")
    table["second"] = 999.0
    table.to_csv(tmp_path / "fuel.csv", index=False, header=[*table.columns[:-1], "fuel_rate_g_s"])
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec("insight2000"), "engine.fuel_map_file", "fuel.csv")))
    one_line(error, "fuel.csv: fuel_rate_g_s: expected each column once")


def test_a_column_of_true_is_no_number(tmp_path: Path) -> None:
    """pandas reads a column of True as booleans, which had run as an efficiency of 1.0."""
    table = pd.read_csv(SHIPPED / "data" / "insight_motor_efficiency_map.csv")
    table["efficiency"] = True
    table.to_csv(tmp_path / "motor.csv", index=False)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec("insight2000"), "motor.efficiency_map_file",
                                                         "motor.csv")))
    one_line(error, "motor.csv: efficiency: expected numbers, not True or False")


@pytest.mark.parametrize("call", [
    lambda c: c.segment(None, 5.0), lambda c: c.segment("a", 5.0), lambda c: c.segment([1, 2], 5.0),
    lambda c: c.resample("1"), lambda c: c.resample(True), lambda c: c.speed_at("x"),
    lambda c: hevsim.cycles.concatenate("x", ["udds"]), lambda c: hevsim.cycles.concatenate("x", "udds"),
])
def test_a_cycles_methods_refuse_wrong_types(call) -> None:
    """TypeError, UFuncTypeError, ValueError and AttributeError had come out of numpy."""
    with pytest.raises(hevsim.InputError) as error:
        call(hevsim.load_cycle("udds"))
    one_line(error, "expected a")


def test_a_step_too_small_to_count_the_steps_of_is_refused() -> None:
    """1369 s in steps of 5e-324 s are infinitely many: OverflowError (cannot convert float infinity to integer)."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_cycle("udds").resample(5e-324)
    one_line(error, "udds: steps of 4.94066e-324 s over 1369 s: expected at most", MAX_STEPS_VARIABLE)


def test_a_factorial_past_any_integer_is_refused() -> None:
    """10^400 combinations had raised OverflowError converting an infinite float."""
    with pytest.raises(hevsim.InputError) as error:
        hevsim.factorial({f"chassis.mass_kg{i}": range(10) for i in range(400)})
    one_line(error, "factorial: values: expected at most")


@pytest.mark.parametrize("values, fragment", [
    ({"chassis.mass_kg": ["900"]},  # had been named simulate_batch's
     "factorial: chassis.mass_kg: expected finite numbers, got ['900']"),
    ({"chassis.mass_kg": [], "battery.capacity_ah": [5.0, 6.0]},  # had made no variant and named no path
     "factorial: chassis.mass_kg: expected at least one value, got []"),
])
def test_a_factorial_names_itself_and_a_path_without_values(values: dict, fragment: str) -> None:
    with pytest.raises(hevsim.InputError) as error:
        hevsim.factorial(values)
    one_line(error, fragment)


def test_a_batchs_workers_and_progress_are_checked() -> None:
    """True had run as one thread and 'no' as a progress bar; numpy's integers were refused."""
    frame = hevsim.simulate_batch("insight2000", "nycc", {"chassis.mass_kg": [1000.0]}, workers=np.int64(1),
                                  progress=False)
    assert len(frame) == 1
    for keywords, fragment in ((dict(workers=True), "workers: expected a number of threads"),
                               (dict(progress="no"), "progress: expected True or False")):
        with pytest.raises(hevsim.InputError) as error:
            hevsim.simulate_batch("insight2000", "nycc", {"chassis.mass_kg": [1000.0]}, **keywords)
        one_line(error, fragment)


# --- tables that would run an impossible car ------------------------------------------------------
def with_table(tmp_path: Path, vehicle: str, key: str, shipped: str, change) -> Path:
    """``vehicle`` with the table under ``key`` (shipped as ``shipped``) edited by ``change(table)``
    (in place, or returned)."""
    table = pd.read_csv(SHIPPED / "data" / shipped)
    changed = change(table)
    table = table if changed is None else changed
    table.to_csv(tmp_path / "table.csv", index=False)
    return write_vehicle(tmp_path, edit(spec(vehicle), key, "table.csv"))


def refused(path: Path, *fragments: str) -> None:
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(path)
    one_line(error, "table.csv", *fragments)


def test_a_fuel_map_short_of_the_governed_speed_is_refused(tmp_path: Path) -> None:
    """Cut at 200 rad/s of an engine turning to 628, the map's last row had run at every speed
    above it: 113 % brake efficiency, 85 mpg on US06 against 58."""
    table = pd.read_csv(SHIPPED / "data" / "insight_engine_fuel_map.csv")
    table[table.speed_rad_s <= 200.0].to_csv(tmp_path / "table.csv", index=False)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, edit(spec("insight2000"), "engine.fuel_map_file", "table.csv")))
    one_line(error, "car.json: engine.max_speed_rad_s: expected at most the fuel map's last speed, 182.736 rad/s")
    with pytest.raises(hevsim.InputError) as error:  # nor may a batch govern it faster
        hevsim.simulate_batch("insight2000", "nycc", {"engine.max_speed_rad_s": [600.0, 700.0]})
    one_line(error, "engine.max_speed_rad_s: expected at most the fuel map's last speed, 628.3185 rad/s")
    # within a map's rounding, accepted: 5,700 rpm where the Geo map's column says 596.9 rad/s
    hevsim.simulate_batch("advisor_small_conventional", "nycc", {"engine.max_speed_rad_s": [5700 * np.pi / 30]})


@pytest.mark.parametrize("scale", [0.5, 0.01])
def test_a_gearbox_map_that_loses_most_of_each_newton_metre_is_refused(tmp_path: Path, scale: float) -> None:
    """At 1 % its loss grew 99 N·m per N·m of output, past what the loop's fixed-point solution of
    T_w = N·T_in − T_loss(T_w) converges on: the energy balance was off by 1.5 MJ on UDDS."""
    path = with_table(tmp_path, "insight2000", "transmission.efficiency_map_file",
                      "insight_transmission_efficiency_map.csv",
                      lambda table: table.__setitem__("efficiency", table.efficiency * scale))
    refused(path, "efficiency", "a loss that grows by at most 0.5 N·m per N·m")


@pytest.mark.parametrize("vehicle, key, shipped", [
    ("insight2000", "transmission.efficiency_map_file", "insight_transmission_efficiency_map.csv"),
    ("advisor_small_series", "reduction.efficiency_map_file", "advisor_tx1spd_transmission_efficiency_map.csv")])
def test_a_gearbox_map_without_braking_torques_is_refused(tmp_path: Path, vehicle: str, key: str, shipped: str) -> None:
    # cut to its driving torques, a map had held its loss at 2 N·m for every braking torque: regeneration through
    # a gearbox of no torque loss, the Insight 74.27 mpg on UDDS against 74.18
    refused(with_table(tmp_path, vehicle, key, shipped, rows("output_torque_Nm", lambda t: t > 0.0)),
            "output_torque_Nm: expected torques below 0 as well as above", "got 2.0")


def test_a_machine_map_in_hundredths_is_refused(tmp_path: Path) -> None:
    """prius_jpn's MG1 at 1 % of its efficiency had run its battery to a SOC of −1.1."""
    path = with_table(tmp_path, "prius_jpn", "generator.efficiency_map_file", "prius_jpn_generator_efficiency_map.csv",
                      lambda table: table.__setitem__("efficiency", table.efficiency * 0.01))
    refused(path, "efficiency", "a machine whose best efficiency is at least 50%")


def test_a_generating_limit_unlike_the_motoring_one_is_refused(tmp_path: Path) -> None:
    """The column had been ignored: a limit of −1 N·m still regenerated at −46.5 N·m."""
    path = with_table(tmp_path, "insight2000", "motor.torque_limits_file", "insight_motor_torque_limits.csv",
                      lambda table: table.__setitem__("max_generating_torque_Nm", -1.0))
    refused(path, "max_generating_torque_Nm", "the motoring limit's mirror")


@pytest.mark.parametrize("vehicle", ["insight2000", "prius_jpn", "advisor_small_series"])
def test_an_open_circuit_voltage_that_falls_with_charge_is_refused(tmp_path: Path, vehicle: str) -> None:
    # module voltages listed from full to empty (by depth of discharge) had run: the Insight 74.25 mpg on UDDS (74.18)
    path = with_table(tmp_path, vehicle, "battery.table_file", "insight_battery_module.csv",
                      lambda table: table.__setitem__("voc_module_V", table.voc_module_V.to_numpy()[::-1]))
    refused(path, "voc_module_V (line 3): expected an open-circuit voltage that does not fall as soc rises",
            "got 7.9143")


def test_an_open_circuit_voltage_with_a_measured_dip_runs(tmp_path: Path) -> None:
    """A plateau's measurement noise (a tenth of a percent below the point before) is no depth-of-discharge column."""
    def dip(table):
        table.loc[5, "voc_module_V"] = table.loc[4, "voc_module_V"] * 0.999
    path = with_table(tmp_path, "insight2000", "battery.table_file", "insight_battery_module.csv", dip)
    assert hevsim.simulate(path, "nycc", 1.0, trace=False).summary.fuel_g > 0.0


def rows(column: str, keep):
    """A ``change`` for ``with_table``: only the rows whose ``column`` passes ``keep``."""
    return lambda table: table[keep(table[column])]


# Tables whose axes stop short of where the model reads them: a look-up holds the edge, and the
# car had run on it without a word.
@pytest.mark.parametrize("vehicle, key, shipped, change, fragments", [
    # the Insight's full-load curve held at 87.2 N·m from 480 rad/s to its governed 628
    ("insight2000", "engine.torque_curves_file", "insight_engine_torque_limits.csv",
     rows("speed_rad_s", lambda s: s < 500.0),
     ("speed_rad_s: expected values from at most 94 to at least 628.3185", "engine.max_speed_rad_s",
      "got (83.7758, 479.8259)")),
    # idling at 94 rad/s on the fuel of 133 rad/s: more than IDLE_BELOW_TABLES below the map
    ("insight2000", "engine.fuel_map_file", "insight_engine_fuel_map.csv", rows("speed_rad_s", lambda s: s > 130.0),
     ("speed_rad_s: expected values from at most 94 ", "engine.idle_speed_rad_s", "got (133.3082, 628.3185)")),
    ("insight2000", "motor.efficiency_map_file", "insight_motor_efficiency_map.csv",
     rows("speed_rad_s", lambda s: s < 500.0), ("speed_rad_s: expected values from at most 0 to at least 628.3185",
                                                 "engine.max_speed_rad_s")),
    ("insight2000", "motor.efficiency_map_file", "insight_motor_efficiency_map.csv",
     rows("torque_Nm", lambda t: t <= 36.0), ("torque_Nm: expected values from at most -46.5 to at least 46.5",
                                              "got (-36.0, 36.0)")),
    # the generating side more than GENERATING_MAP_SHORTFALL short (the shipped map's -36 N·m is within it)
    ("insight2000", "motor.efficiency_map_file", "insight_motor_efficiency_map.csv",
     rows("torque_Nm", lambda t: t >= -20.0), ("torque_Nm: expected values from at most -46.5", "got (-20.0, 46.5)")),
    ("advisor_small_series", "machine.efficiency_map_file", "advisor_ac75_motor_efficiency_map.csv",
     rows("speed_rad_s", lambda s: s < 900.0), ("to at least 1047.198", "machine's torque curve, which ends there")),
    ("prius_jpn", "generator.efficiency_map_file", "prius_jpn_generator_efficiency_map.csv",
     rows("speed_rad_s", lambda s: s < 500.0), ("speed_rad_s: expected values from at most 0 to at least 575.9587",
                                                 "generator.max_speed_rad_s")),
    ("prius_jpn", "motor.torque_limits_file", "prius_jpn_motor_torque_limits.csv",
     rows("speed_rad_s", lambda s: s < 500.0), ("speed_rad_s: expected values from at most 0 to at least 628.3185",
                                                 "motor.max_speed_rad_s")),
    ("advisor_small_series", "battery.table_file", "advisor_pb25_battery_module.csv", rows("soc", lambda s: s >= 0.3),
     ("soc: expected values from at most 0.2 to at least 0.95", "SOC window", "got (0.3, 1.0)")),
    ("insight2000", "battery.table_file", "insight_battery_module.csv", rows("soc", lambda s: (s > 0.05) & (s < 0.95)),
     ("soc: expected values from at most 0 to at least 1", "no SOC window", "got (0.1, 0.9)")),
    # FASTSim's curves against the fraction of full power: the Leaf's held its 0.95 at 40 % up to full power
    ("leaf2016", "machine.efficiency_file", "fastsim_leaf2016_motor_efficiency.csv",
     rows("power_fraction", lambda f: f <= 0.4), ("power_fraction: expected values from at most 0 to at least 1",
                                                  "no power to full power", "got (0.0, 0.4)")),
    ("fusion2012", "engine.efficiency_file", "fastsim_fusion2012_engine_efficiency.csv",
     rows("power_fraction", lambda f: f >= 0.1), ("power_fraction: expected values from at most 0 to at least 1",
                                                  "got (0.1, 1.0)")),
])
def test_a_table_short_of_where_the_model_reads_it_is_refused(tmp_path: Path, vehicle: str, key: str, shipped: str,
                                                                change, fragments: tuple[str, ...]) -> None:
    refused(with_table(tmp_path, vehicle, key, shipped, change), *fragments)


def test_a_table_short_of_where_the_model_reads_it_is_refused_on_the_command_line(tmp_path: Path, capsys) -> None:
    path = with_table(tmp_path, "prius_jpn", "battery.table_file", "insight_battery_module.csv",
                      rows("soc", lambda s: s <= 0.7))
    code, out, err = in_process(["run", "--vehicle", str(path), "--cycle", "nycc"], capsys)
    assert code == 2 and out == "" and len(err.splitlines()) == 1, err
    assert "table.csv: soc: expected values from at most 0.4 to at least 0.8" in err and "got (0.0, 0.7)" in err
    # nor may a batch, or --set, turn a machine faster than its tables go
    code, out, err = in_process(["run", "--vehicle", "prius_jpn", "--cycle", "nycc", "--set",
                                 "motor.max_speed_rad_s=700"], capsys)
    assert code == 2 and out == "" and len(err.splitlines()) == 1, err
    assert "prius_jpn_motor_torque_limits.csv: speed_rad_s: expected values from at most 0 to at least 700" in err


def test_a_table_short_of_where_the_model_reads_it_is_named_by_its_path(tmp_path: Path) -> None:
    """A copy beside the vehicle file under the shipped table's name had been named by that name
    alone, as if the shipped table were short; a batch's variant had named its column alone."""
    table = pd.read_csv(SHIPPED / "data" / "insight_battery_module.csv")
    table[table.soc <= 0.7].to_csv(tmp_path / "insight_battery_module.csv", index=False)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, spec("insight2000")))
    one_line(error, f"{tmp_path / 'insight_battery_module.csv'}: soc: expected values from at most 0 to at least 1")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate_batch("prius_jpn", "nycc", {"motor.max_speed_rad_s": [600.0, 700.0]})
    one_line(error, "simulate_batch: variant 1: ", f"{SHIPPED / 'data' / 'prius_jpn_motor_torque_limits.csv'}: "
             "speed_rad_s: expected values from at most 0 to at least 700")


def test_every_shipped_vehicle_reads_its_tables_within_their_axes_or_the_stated_allowances() -> None:
    """The shipped tables load: the one idle below its engine's tables (ADVISOR's 800 rpm on the
    Geo map from 998 rpm, 19.8 %) and the one generating side short of its machine's curve
    (MC_INSIGHT_draft's -36 of -46.5 N·m, 22.6 %) within IDLE_BELOW_TABLES and
    GENERATING_MAP_SHORTFALL; every other axis covers its range."""
    from hevsim.vehicles import tables

    for name in hevsim.list_vehicles():
        hevsim.load_vehicle(name)
    conventional = hevsim.load_vehicle("advisor_small_conventional")
    lowest = conventional.maps.fuel_speed_rad_s[0][0]
    assert 0.19 < 1.0 - conventional.spec.engine.idle_speed_rad_s / lowest < tables.IDLE_BELOW_TABLES
    insight = hevsim.load_vehicle("insight2000")
    short = 1.0 + insight.maps.motor_torque_nm[0][0] / np.max(insight.maps.motor_max_torque_nm)
    assert 0.22 < short < tables.GENERATING_MAP_SHORTFALL


# --- files and names ---------------------------------------------------------------------------
@pytest.mark.parametrize("encoding", ["utf-16", "latin-1"])
def test_a_vehicle_file_not_in_utf8_is_told_so(tmp_path: Path, encoding: str) -> None:
    """A UTF-16 file (Notepad's "Unicode") had been reported as a number of thousands of digits."""
    path = tmp_path / "car.json"
    path.write_text(json.dumps(spec("insight2000")).replace("insight2000", "insight2000 é"), encoding=encoding)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(path)
    one_line(error, "car.json", "a JSON file in UTF-8 text")


def test_an_escape_that_stands_for_no_character_is_refused(tmp_path: Path) -> None:
    """A name of "\\ud800" had run, then raised a traceback printing the report."""
    text = json.dumps(spec("insight2000")).replace('"name": "insight2000"', '"name": "\\ud800"')
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, text))
    one_line(error, "name", "a \\ud800-\\udfff escape alone stands for no character")


def test_an_escape_in_a_key_is_named_by_its_path(tmp_path: Path) -> None:
    text = json.dumps(spec("insight2000")).replace('"idle_speed_rad_s"', '"idle_\\udc00speed_rad_s"')
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, text))
    one_line(error, "engine.idle_\\udc00speed_rad_s: expected text")
    str(error.value).encode("utf-8")  # printable: the command line prints it


@pytest.mark.parametrize("key, field", [("mass_kg ", "chassis.'mass_kg '"), ("mass\nkg", "chassis.'mass\\nkg'")])
def test_a_key_with_a_space_in_it_is_named_as_written(tmp_path: Path, key: str, field: str) -> None:
    """The error's one line had named 'mass_kg ' as mass_kg: "chassis.mass_kg: expected no such key
    (did you mean 'mass_kg'?)"."""
    raw = spec("insight2000")
    raw["chassis"][key] = raw["chassis"].pop("mass_kg")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(write_vehicle(tmp_path, raw))
    one_line(error, f"{field}: expected no such key")


def test_a_copy_saved_under_a_shipped_name_is_named_by_its_path(tmp_path: Path) -> None:
    path = write_vehicle(tmp_path, edit(spec("insight2000"), "chassis.mass_kg", 1500.0), "insight2000.json")
    assert hevsim.load_vehicle(path).name == str(path)


def test_a_batch_of_no_overrides_is_refused() -> None:
    for call in (lambda: hevsim.simulate_batch("insight2000", "nycc", {}), lambda: hevsim.variant("insight2000", {}, 0)):
        with pytest.raises(hevsim.InputError) as error:
            call()
        one_line(error, "overrides", "at least one schema path and its values")


@pytest.mark.parametrize("option, suffix", [("--cycle", ".csv"), ("--vehicle", ".json")])
def test_a_file_named_like_a_shipped_name_is_told_how_to_be_read(tmp_path: Path, capsys, monkeypatch, option: str,
                                                                 suffix: str) -> None:
    """A bare name is a shipped one's: a file ``no_ext`` had been refused with the shipped names
    alone, as if it were not there."""
    monkeypatch.chdir(tmp_path)
    write_cycle(tmp_path, "time_s,speed_mps\n0,0\n10,5\n20,0\n", "no_ext")
    args = {"--cycle": "nycc", "--vehicle": "insight2000", option: "no_ext"}
    code, out, err = in_process(["run", "--vehicle", args["--vehicle"], "--cycle", args["--cycle"]], capsys)
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert f"no_ext: {option[2:]}: expected one of" in err
    assert err.rstrip().endswith(f"(a file is read by a path with a {suffix} suffix or a folder in it: ./no_ext)")
    code, _, err = in_process(["run", "--vehicle", "insight2000", "--cycle", "no_such_cycle"], capsys)
    assert code == 2 and "folder in it" not in err  # no file of that name: the shipped names alone


@pytest.mark.parametrize("args, option", [(["run", "--vehicle", "insight2000", "--cycle", ""], "--cycle"),
                                          (["run", "--vehicle", " ", "--cycle", "nycc"], "--vehicle"),
                                          (["vehicles", "--show", ""], "--show")])
def test_a_blank_name_is_named_by_its_option(capsys, args: list[str], option: str) -> None:
    """A blank name (an unset shell variable) had been the error's source: ': cycle: expected one
    of ...', naming nothing."""
    code, out, err = in_process(args, capsys)
    assert code == 2 and out == "" and len(err.splitlines()) == 1, err
    assert err.startswith(f"hevsim: error: {option}: expected a shipped ") and "or the path of a" in err
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_cycle("") if option == "--cycle" else hevsim.load_vehicle("")
    one_line(error, f"argument: {'cycle' if option == '--cycle' else 'vehicle'}: expected a shipped ")
