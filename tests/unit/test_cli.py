"""The command line: in-process through ``hevsim.cli.main`` and as a real process (``python -m hevsim.cli``).

Contract (hevsim.errors, hevsim.cli): bad input exits with status 2 and one stderr line
``hevsim...: error: ...``, never a traceback; a run prints its summary as a table or JSON.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import subprocess
import sys
from functools import partial
from pathlib import Path

import pandas as pd
import pytest

import hevsim
from hevsim.limits import MAX_VARIANTS_VARIABLE

from ..helpers import in_process, spec

SRC = Path(hevsim.__file__).resolve().parents[1]
SHIPPED = SRC / "hevsim" / "vehicles"

SUMMARY_KEYS = {"distance_m", "fuel_g", "fuel_l", "fuel_l_per_100km", "mpg_us", "energy_regen_braking_j",
                "energy_charge_engine_j", "energy_consumed_j", "soc_start", "soc_end", "wheel_energy_positive_j",
                "wheel_energy_braking_j", "speed_error_max_mps", "energy_balance_residual_j"}
VEHICLE_KEYS = {"mass_kg": "mass_kg", "rolling_resistance_coefficient": "rolling_resistance_coefficient",
                "drag_coefficient": "drag_coefficient", "frontal_area_m2": "frontal_area_m2",
                "axle_loss_torque_nm": "axle_loss_torque_nm", "axle_loss_torque_per_kg_nm": "axle_loss_torque_per_kg_nm"}
SI_SUFFIXES = ("_s", "_m", "_mps", "_mps2", "_rad_s", "_nm", "_g_s", "_w", "_a", "_v", "_n", "_j", "_k", "_c")
# Dimensionless columns: a count (gears, from 1), a 0/1 flag (the engine running, the strategy's
# engine-on choice), a label, a ratio.
DIMENSIONLESS = {"grade", "gear", "clutch", "engaged_gear", "gear_before", "u_gear", "engine_running", "u_engine_on", "mode", "limit", "soc"}


def as_process(args: list[str], capsys=None) -> tuple[int, str, str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(SRC), os.environ.get("PYTHONPATH")])))
    done = subprocess.run([sys.executable, "-m", "hevsim.cli", *args], capture_output=True, text=True, env=env,
                          timeout=300)
    return done.returncode, done.stdout, done.stderr


RUNNERS = [pytest.param(in_process, id="in-process"), pytest.param(as_process, id="subprocess")]


@pytest.fixture
def short_cycle(tmp_path: Path) -> Path:
    """A 20 s start-accelerate-stop cycle (20 steps at the default 1 s)."""
    path = tmp_path / "short.csv"
    path.write_text("time_s,speed_mps\n0,0\n5,3\n10,5\n15,0\n20,0\n", encoding="utf-8")
    return path


# --- bad input ----------------------------------------------------------------------------------

def bad_inputs(tmp_path: Path) -> dict[str, tuple[list[str], str]]:
    """case -> (arguments, text the single error line must contain)."""
    cycle = tmp_path / "malformed.csv"
    cycle.write_text("time_s,speed_mps\n0,0\n1,abc\n", encoding="utf-8")
    raw = json.loads((SHIPPED / "thesis.json").read_text(encoding="utf-8"))
    raw["chassis"]["mass_kgg"] = 1500.0
    vehicle = tmp_path / "bad_key.json"
    vehicle.write_text(json.dumps(raw), encoding="utf-8")
    return {
        "unknown-cycle": (["run", "--vehicle", "thesis", "--cycle", "ftp99"], "ftp99: cycle: expected one of"),
        "unknown-vehicle": (["run", "--vehicle", "prius", "--cycle", "nycc"], "prius: vehicle: expected one of"),
        "malformed-cycle": (["run", "--vehicle", "thesis", "--cycle", str(cycle)],
                            f"{cycle}: speed_mps (line 3): expected a number, got 'abc'"),
        "bad-vehicle-key": (["run", "--vehicle", str(vehicle), "--cycle", "nycc"], f"{vehicle}: chassis.mass_kgg:"),
        "missing-option": (["run", "--vehicle", "thesis"], "the following arguments are required: --cycle"),
        "dt-zero": (["run", "--vehicle", "thesis", "--cycle", "nycc", "--dt", "0"],
                  "error: --dt: expected a time step"),
        "dt-too-large": (["run", "--vehicle", "thesis", "--cycle", "nycc", "--dt", "5"],
                  "error: --dt: expected a time step"),
        "dt-not-a-number": (["run", "--vehicle", "thesis", "--cycle", "nycc", "--dt", "fast"], "invalid float value"),
        "soc-out-of-range": (["run", "--vehicle", "thesis", "--cycle", "nycc", "--soc-initial", "1.5"],
                             "error: --soc-initial: expected a state of charge between 0 and 1"),
        "show-unknown": (["vehicles", "--show", "prius"], "prius: vehicle: expected one of"),
        "set-not-a-number": (["run", "--vehicle", "thesis", "--cycle", "nycc", "--set", "chassis.mass_kg=heavy"],
                             "error: --set: expected PATH=VALUE with a number"),
        "set-unknown-path": (["perf", "--vehicle", "thesis", "--set", "chassis.mas_kg=900"],
                             "error: --set: chassis.mas_kg: expected a value a batch can vary on thesis"),
        "set-out-of-range": (["run", "--vehicle", "thesis", "--cycle", "nycc", "--set", "chassis.mass_kg=-5"],
                             "error: --set: chassis.mass_kg: expected a value in"),
        "no-command": ([], "arguments are required: command"),
        "option-twice": (["run", "--vehicle", "thesis", "--cycle", "nycc", "--cycle", "hwfet"],
                         "argument --cycle: expected it once, got 'nycc' and 'hwfet'"),  # had run hwfet alone
        "option-twice-abbreviated": (["perf", "--vehicle", "thesis", "--veh", "insight2000"],
                                     "argument --vehicle: expected it once, got 'thesis' and 'insight2000'"),
        "vary-not-values": (["batch", "--vehicle", "thesis", "--cycle", "nycc", "--vary", "chassis.mass_kg=900:1000"],
                            "error: --vary: expected PATH=VALUES: numbers a,b,c or START:STOP:COUNT"),
        "vary-unknown-path": (["batch", "--vehicle", "thesis", "--cycle", "nycc", "--vary", "chassis.mas_kg=900,950"],
                              "error: --vary: chassis.mas_kg: expected a value a batch can vary on thesis"),
        "vary-out-of-range": (["batch", "--vehicle", "thesis", "--cycle", "nycc", "--vary", "chassis.mass_kg=-5,900"],
                              "error: --vary: chassis.mass_kg: expected a value in"),
        "vary-count-infinite": (["batch", "--vehicle", "thesis", "--cycle", "nycc", "--vary",
                                 "chassis.mass_kg=900:1000:inf"], "error: --vary: expected PATH=VALUES"),
        "vary-count-nan": (["batch", "--vehicle", "thesis", "--cycle", "nycc", "--vary",
                            "chassis.mass_kg=900:1000:nan"], "error: --vary: expected PATH=VALUES"),
        "vary-ends-too-far-apart": (["batch", "--vehicle", "thesis", "--cycle", "nycc", "--vary",
                                     "chassis.mass_kg=-1e308:1e308:3"], "error: --vary: expected PATH=VALUES"),
        "vary-too-many": (["batch", "--vehicle", "thesis", "--cycle", "nycc", "--vary", "chassis.mass_kg=900:1000:5000",
                           "--vary", "battery.capacity_ah=4:8:5000"], "error: --vary: values: expected at most"),
        "set-and-vary": (["batch", "--vehicle", "thesis", "--cycle", "nycc", "--vary", "chassis.mass_kg=900,950",
                          "--set", "chassis.mass_kg=1000"], "error: --set: expected a path that is not also varied"),
        "batch-of-a-test": (["batch", "--vehicle", "thesis", "--cycle", "ftp75", "--vary", "chassis.mass_kg=900"],
                            "error: --cycle: expected a single cycle"),
        "batch-of-an-unknown-cycle": (["batch", "--vehicle", "thesis", "--cycle", "factorial", "--vary",
                                       "chassis.mass_kg=900"], "error: factorial: cycle: expected one of"),
        "batch-onto-its-cycle": (["batch", "--vehicle", "thesis", "--cycle", str(cycle), "--vary",
                                  "chassis.mass_kg=900", "--out", str(cycle), "--force"],
                                 "--out: expected a file of its own (it is also --cycle)"),
    }


CASES = ["unknown-cycle", "unknown-vehicle", "malformed-cycle", "bad-vehicle-key", "missing-option", "dt-zero",
         "dt-too-large", "dt-not-a-number", "soc-out-of-range", "show-unknown", "no-command", "option-twice",
         "option-twice-abbreviated", "set-not-a-number", "set-unknown-path", "set-out-of-range", "vary-not-values",
         "vary-unknown-path", "vary-out-of-range", "vary-count-infinite", "vary-count-nan", "vary-ends-too-far-apart",
         "vary-too-many", "set-and-vary", "batch-of-a-test", "batch-of-an-unknown-cycle", "batch-onto-its-cycle"]


@pytest.mark.parametrize("runner", RUNNERS)
@pytest.mark.parametrize("case", CASES)
def test_bad_input_exits_2_with_one_stderr_line(tmp_path: Path, capsys, runner, case: str) -> None:
    """Exit status 2, nothing on stdout, exactly one stderr line, no traceback."""
    args, fragment = bad_inputs(tmp_path)[case]
    code, out, err = runner(args, capsys)
    assert code == 2
    assert out == ""
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("hevsim") and ": error: " in lines[0]
    assert "Traceback" not in err
    assert fragment in lines[0]


def test_a_reader_that_leaves_early_gets_no_traceback(short_cycle: Path) -> None:
    """``hevsim run ... | head``: the pipe closes before the summary is written."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(SRC), os.environ.get("PYTHONPATH")])))
    process = subprocess.Popen([sys.executable, "-m", "hevsim.cli", "run", "--vehicle", "thesis", "--cycle",
                                str(short_cycle), "--format", "json"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=env)
    process.stdout.close()
    err = process.stderr.read()
    assert process.wait(timeout=300) == 1
    assert err == ""


def test_a_closed_standard_output_is_told_before_the_run(short_cycle: Path) -> None:
    """``hevsim batch ... >&-``: Python gives no ``sys.stdout`` at all; the batch had run, printed
    nothing and ended in a traceback."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(SRC), os.environ.get("PYTHONPATH")])))
    done = subprocess.run([sys.executable, "-m", "hevsim.cli", "batch", "--vehicle", "thesis", "--cycle",
                           str(short_cycle), "--vary", "chassis.mass_kg=900,1000"], stderr=subprocess.PIPE, text=True,
                          env=env, timeout=300, preexec_fn=partial(os.close, 1))
    assert done.returncode == 1
    assert done.stderr == "hevsim: error: standard output: expected a writable output (it is closed)\n"


# --- run ----------------------------------------------------------------------------------------

def test_run_json_summary_keys_and_vehicle_values(capsys) -> None:
    """--format json parses; has the summary keys; its vehicle block equals insight2000.json's chassis."""
    code, out, err = in_process(["run", "--vehicle", "insight2000", "--cycle", "nycc", "--dt", "0.5",
                                 "--format", "json"], capsys)
    assert code == 0 and err == ""
    summary = json.loads(out)
    assert SUMMARY_KEYS <= summary.keys()
    chassis = json.loads((SHIPPED / "insight2000.json").read_text(encoding="utf-8"))["chassis"]
    assert summary["vehicle"] == {key: chassis[key] for key in VEHICLE_KEYS}
    assert summary["vehicle_name"] == "insight2000" and summary["cycle"] == "nycc"
    assert summary["distance_m"] == pytest.approx(1898.0, rel=0.02)  # NYCC 1.18 mi (US EPA)
    assert summary["fuel_g"] > 0.0 and summary["soc_start"] == 0.6


def test_set_runs_the_variant_the_batch_would(capsys) -> None:
    """``--set chassis.mass_kg=1100 --set chassis.drag_coefficient=0.3``: the run of
    ``hevsim.variant`` with those values, heavier and draggier than the shipped car, so it burns more."""
    code, out, _ = in_process(["run", "--vehicle", "insight2000", "--cycle", "udds", "--format", "json",
                               "--set", "chassis.mass_kg=1100", "--set", "chassis.drag_coefficient=0.3"], capsys)
    assert code == 0
    changed = hevsim.variant("insight2000", {"chassis.mass_kg": [1100.0], "chassis.drag_coefficient": [0.3]}, 0)
    expected = hevsim.simulate(changed, "udds", trace=False).summary
    report = json.loads(out)
    assert report["fuel_g"] == pytest.approx(expected.fuel_g, rel=1e-12)
    assert report["fuel_g"] > hevsim.simulate("insight2000", "udds", trace=False).summary.fuel_g
    assert report["vehicle"]["mass_kg"] == 1100.0


def test_run_default_table_output(capsys, short_cycle: Path) -> None:
    """The default output is a table, one "name  value" row per line, naming vehicle and cycle."""
    code, out, _ = in_process(["run", "--vehicle", "thesis", "--cycle", str(short_cycle)], capsys)
    assert code == 0
    rows = dict(line.split(None, 1) for line in out.splitlines() if line.startswith(("vehicle ", "cycle ")))
    assert rows == {"vehicle": "thesis (ima_parallel)", "cycle": "short"}


def test_run_shows_the_behaviour(capsys) -> None:
    """The table shows the shares, the gears, the starts and the battery's throughput; the JSON
    summary has them in its ``behaviour`` block."""
    code, out, _ = in_process(["run", "--vehicle", "insight2000", "--cycle", "nycc", "--dt", "0.5"], capsys)
    assert code == 0
    rows = dict(line.split("  ", 1) for line in out.splitlines() if "  " in line)
    for name in ("wheel energy out, by mode", "time in each gear", "engine starts", "battery throughput"):
        assert name in {row.strip() for row in rows}, name
    code, out, _ = in_process(["run", "--vehicle", "leaf2016", "--cycle", "nycc", "--dt", "0.5", "--format", "json"],
                              capsys)
    behaviour = json.loads(out)["behaviour"]
    assert behaviour["engine_starts"] == 0 and behaviour["gear_share"] == {} and behaviour["battery_out_ah"] is None


def test_trace_csv_columns_and_rows(tmp_path: Path, capsys, short_cycle: Path) -> None:
    """--trace: one row per step (duration/dt), every numeric column named with its SI unit or dimensionless."""
    trace = tmp_path / "trace.csv"
    code, out, _ = in_process(["run", "--vehicle", "insight2000", "--cycle", str(short_cycle), "--format", "json",
                               "--trace", str(trace)], capsys)
    assert code == 0
    summary = json.loads(out)
    frame = pd.read_csv(trace)
    assert len(frame) == round(summary["duration_s"] / summary["dt_s"]) == 20
    for column in frame.select_dtypes("number").columns:  # text columns are labels, not quantities
        assert column.endswith(SI_SUFFIXES) or column in DIMENSIONLESS, column
    assert {"time_s", "speed_mps", "engine_speed_rad_s", "fuel_rate_g_s", "battery_terminal_w"} <= set(frame.columns)
    assert frame["time_s"].iloc[0] == 0.0 and frame["time_s"].diff().iloc[1:].round(12).eq(summary["dt_s"]).all()


@pytest.mark.parametrize("runner", RUNNERS)
def test_trace_is_not_overwritten_without_force(tmp_path: Path, capsys, short_cycle: Path, runner) -> None:
    """An existing trace file is kept (exit 2, file unchanged) unless --force is given."""
    trace = tmp_path / "trace.csv"
    base = ["run", "--vehicle", "thesis", "--cycle", str(short_cycle), "--trace", str(trace)]
    assert runner(base, capsys)[0] == 0
    before = trace.read_bytes()
    assert len(pd.read_csv(trace)) == 20

    code, out, err = runner(base + ["--dt", "0.2"], capsys)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "--force" in err and "Traceback" not in err
    assert trace.read_bytes() == before

    code, _, _ = runner(base + ["--dt", "0.2", "--force"], capsys)
    assert code == 0
    assert len(pd.read_csv(trace)) == 100


def test_no_output_is_written_onto_a_table_the_vehicle_reads(tmp_path: Path, capsys, short_cycle: Path) -> None:
    """Even with --force: the trace had replaced the battery table beside the vehicle file, and the
    vehicle then failed to load."""
    vehicle = tmp_path / "car.json"
    vehicle.write_text(json.dumps(spec("insight2000")))
    table = tmp_path / "insight_battery_module.csv"
    shutil.copy(SHIPPED / "data" / table.name, table)
    before = table.read_bytes()
    code, out, err = in_process(["run", "--vehicle", str(vehicle), "--cycle", str(short_cycle), "--trace", str(table),
                                 "--force"], capsys)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "a file of its own (it is also a table of --vehicle)" in err
    assert table.read_bytes() == before


def test_a_link_to_nothing_is_not_replaced_without_force(tmp_path: Path, capsys, short_cycle: Path) -> None:
    link = tmp_path / "trace.csv"
    link.symlink_to(tmp_path / "missing" / "target.csv")
    code, _, err = in_process(["run", "--vehicle", "thesis", "--cycle", str(short_cycle), "--trace", str(link)], capsys)
    assert code == 2 and "--force" in err and link.is_symlink()


def test_a_limit_set_in_the_environment_is_named_as_such(capsys, monkeypatch) -> None:
    """The variable's error had been put down to --set."""
    monkeypatch.setenv(MAX_VARIANTS_VARIABLE, "0")
    code, _, err = in_process(["run", "--vehicle", "insight2000", "--cycle", "nycc", "--set", "chassis.mass_kg=900"],
                              capsys)
    assert code == 2 and err.startswith(f"hevsim: error: {MAX_VARIANTS_VARIABLE}: ")


def test_a_plot_format_that_needs_latex_is_not_offered(capsys) -> None:
    code, _, err = in_process(["run", "--vehicle", "insight2000", "--cycle", "nycc", "--plot", "run.pgf"], capsys)
    assert code == 2 and "--plot: expected a plot file name ending in one of" in err and ".png" in err


# --- listings -----------------------------------------------------------------------------------

def test_cycles_lists_the_shipped_cycles(capsys) -> None:
    code, out, _ = in_process(["cycles"], capsys)
    assert code == 0
    cycles, procedures = out.split("\n\n")
    names = {line.split()[0] for line in cycles.splitlines()[1:]}
    assert {"nycc", "hwfet", "udds"} <= names
    assert names == set(hevsim.list_cycles())
    assert [line.split()[0] for line in procedures.splitlines()[1:]] == ["ftp75", "hwfet_epa"]


def test_vehicles_lists_the_shipped_vehicles(capsys) -> None:
    code, out, _ = in_process(["vehicles"], capsys)
    assert code == 0
    rows = [line.split()[:2] for line in out.splitlines()[1:]]
    assert rows == [["advisor_small_conventional", "conventional"], ["advisor_small_series", "series"],
                    ["fusion2012", "conventional"], ["insight2000", "ima_parallel"], ["leaf2016", "bev"],
                    ["prius_jpn", "power_split"], ["thesis", "ima_parallel"], ["volt2016", "series"]]


def test_vehicles_show_prints_a_file_that_runs(tmp_path: Path, capsys, short_cycle: Path) -> None:
    """`vehicles --show insight2000` is the shipped JSON; saved elsewhere it runs (tables found among shipped)."""
    code, out, _ = in_process(["vehicles", "--show", "insight2000"], capsys)
    assert code == 0
    assert json.loads(out) == json.loads((SHIPPED / "insight2000.json").read_text(encoding="utf-8"))
    copy = tmp_path / "my_insight.json"
    copy.write_text(out, encoding="utf-8")
    code, out, err = in_process(["run", "--vehicle", str(copy), "--cycle", str(short_cycle), "--format", "json"],
                                capsys)
    assert code == 0, err
    assert json.loads(out)["vehicle_name"] == "my_insight"  # an edited copy is not the shipped car


def test_perf_prints_every_figure_as_json(capsys) -> None:
    code, out, err = in_process(["perf", "--vehicle", "leaf2016", "--format", "json"], capsys)
    figures = json.loads(out)
    assert code == 0 and err == ""
    assert {"zero_to_60_mph_s", "zero_to_100_kmh_s", "passing_50_to_70_mph_s", "top_speed_kmh", "top_speed_status",
            "gradeability_55_mph_percent", "launch_limits"} <= set(figures)
    assert figures["top_speed_status"] == "sustained"
    assert figures["vehicle"] == "leaf2016" and figures["dt_s"] == 0.025
    published = figures["published"][0]  # its times named with their unit, as every other figure is
    assert published["figure"] == "0-60 mph" and published["published_s"] == 10.0 and published["model_s"] > 0.0


def test_perf_table_shows_the_published_figure_beside_the_model(capsys) -> None:
    code, out, _ = in_process(["perf", "--vehicle", "insight2000"], capsys)
    assert code == 0 and "published 0-100 km/h" in out and "Canadian Auto Press" in out
    assert "10.9 s (model 11.62 s, +6.6 %" in out


def test_an_electric_only_run_names_its_battery_energy_not_a_share_of_no_fuel(capsys) -> None:
    """The Volt on NYCC burns nothing: its correction had read "net battery +0.00 % of fuel energy"."""
    code, out, _ = in_process(["run", "--vehicle", "volt2016", "--cycle", "nycc"], capsys)
    correction = next(line for line in out.splitlines() if line.startswith("SOC correction"))
    assert code == 0 and correction.endswith("kWh, no fuel burnt (electric only)") and "% of fuel" not in correction
    code, out, _ = in_process(["run", "--vehicle", "volt2016", "--cycle", "nycc", "--format", "json"], capsys)
    assert json.loads(out)["soc_correction"]["net_battery_share_of_fuel"] is None


def test_compare_optimal_json_gives_the_price_its_corrected_fuel_was_reckoned_at(capsys) -> None:
    """The table prints the DP's grams per unit of SOC; the JSON had left it out, so its fuel at the start SOC could
    not be told from its raw fuel and SOC."""
    code, out, err = in_process(["run", "--vehicle", "insight2000", "--cycle", "nycc", "--compare-optimal",
                                 "--format", "json"], capsys)
    assert code == 0, err
    for row in json.loads(out):
        assert row["fuel_g_at_start_soc"] == pytest.approx(
            row["fuel_g"] + row["fuel_per_soc_g"] * (row["soc_start"] - row["soc_end"]), rel=1e-12)


def test_a_gradeability_at_the_searchs_ceiling_reads_as_a_lower_bound(capsys) -> None:
    """A 500 kg Fusion holds 55 mph up the steepest grade searched: that had read as a measured 60.00 %."""
    args = ["perf", "--vehicle", "fusion2012", "--set", "chassis.mass_kg=500"]
    code, out, _ = in_process(args, capsys)
    assert code == 0
    assert "60.00 % (held on the steepest grade searched: a lower bound)" in out
    code, out, _ = in_process(args + ["--format", "json"], capsys)
    figures = json.loads(out)
    assert figures["gradeability_55_mph_percent"] == 60.0 and figures["gradeability_55_mph_lower_bound"] is True


@pytest.mark.parametrize("args, names", [
    (["perf", "--vehicle", "no_such_car"], "vehicle"),
    (["perf", "--vehicle", "leaf2016", "--dt", "5"], "--dt"),
])
def test_perf_refuses_bad_input_in_one_line(args: list[str], names: str, capsys) -> None:
    code, out, err = in_process(args, capsys)
    assert code == 2 and out == "" and err.count("\n") == 1 and names in err


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize("stream", [Terminal, io.StringIO], ids=["terminal", "pipe"])
def test_compiling_is_said_once_on_a_terminal_and_never_to_a_pipe(monkeypatch, stream) -> None:
    """A first run compiles for a minute or more: the command line says so, once, where a person
    watches it, and adds nothing to a log or a pipe."""
    from numba import njit
    from numba.core import event

    from hevsim.cli import COMPILING, CompileNotice

    monkeypatch.setattr(sys, "stderr", stream())
    with event.install_listener("numba:compile", CompileNotice()):
        njit(lambda x: x + 1)(1)
        njit(lambda x: x * 2)(1)
    said = sys.stderr.getvalue().splitlines()
    assert said == ([COMPILING] if stream is Terminal else [])
    assert COMPILING.startswith("hevsim: compiling")


# --- batch --------------------------------------------------------------------------------------

def test_batch_runs_every_combination_as_the_batch_would(capsys, short_cycle: Path) -> None:
    """``--vary`` lists and START:STOP:COUNT ranges make a full factorial; each CSV row is the
    variant's own run, to the last digit a CSV keeps."""
    code, out, err = in_process(["batch", "--vehicle", "insight2000", "--cycle", str(short_cycle),
                                 "--vary", "chassis.mass_kg=900:1100:3", "--vary", "battery.capacity_ah=5,6.5",
                                 "--set", "chassis.drag_coefficient=0.3"], capsys)
    assert code == 0 and err == ""
    table = pd.read_csv(io.StringIO(out))
    assert table[["chassis.mass_kg", "battery.capacity_ah"]].values.tolist() == [
        [m, c] for m in (900.0, 1000.0, 1100.0) for c in (5.0, 6.5)]
    for i, row in table.iterrows():
        one = hevsim.variant("insight2000", {"chassis.mass_kg": [row["chassis.mass_kg"]],
                                             "battery.capacity_ah": [row["battery.capacity_ah"]],
                                             "chassis.drag_coefficient": [0.3]}, 0)
        assert row.fuel_g == pytest.approx(hevsim.simulate(one, str(short_cycle), trace=False).summary.fuel_g,
                                           rel=1e-12), i
    assert (table["vehicle.drag_coefficient"] == 0.3).all()


def test_a_batch_table_names_the_values_set_for_every_variant(capsys, short_cycle: Path) -> None:
    """A sweep's table had shown only the varied paths: one made with --set battery.capacity_ah=10 read as the
    file's."""
    code, out, _ = in_process(["batch", "--vehicle", "insight2000", "--cycle", str(short_cycle), "--vary",
                               "chassis.mass_kg=900,1000", "--set", "battery.capacity_ah=10"], capsys)
    table = pd.read_csv(io.StringIO(out))
    assert code == 0 and list(table.columns[:3]) == ["chassis.mass_kg", "battery.capacity_ah", "vehicle_name"]
    assert (table["battery.capacity_ah"] == 10.0).all()


def test_batch_writes_its_table_once_and_not_over_a_file_unasked(tmp_path: Path, capsys, short_cycle: Path) -> None:
    out = tmp_path / "sweep.csv"
    args = ["batch", "--vehicle", "thesis", "--cycle", str(short_cycle), "--vary", "chassis.mass_kg=1200,1300",
            "--out", str(out)]
    code, printed, _ = in_process(args, capsys)
    assert code == 0 and printed.startswith("wrote 2 variants of thesis on short to ")
    assert len(pd.read_csv(out)) == 2
    out.write_text("mine", encoding="utf-8")
    code, printed, err = in_process(args, capsys)
    assert code == 2 and printed == "" and "--out: expected a file that does not exist yet" in err
    assert out.read_text(encoding="utf-8") == "mine"
    assert in_process([*args, "--force"], capsys)[0] == 0 and len(pd.read_csv(out)) == 2


def test_batch_says_where_it_wrote_a_file_name_that_is_not_utf8(tmp_path: Path, capsys, short_cycle: Path) -> None:
    """Its undecodable byte (read as a lone surrogate) had ended the batch, its table written, in a
    traceback on a terminal that takes UTF-8 only (as capsys does)."""
    try:
        out = tmp_path / os.fsdecode(b"\xff.csv")
        out.write_text("", encoding="utf-8")
        out.unlink()
    except (OSError, UnicodeError):
        pytest.skip("the file system takes no such name")
    code, printed, err = in_process(["batch", "--vehicle", "thesis", "--cycle", str(short_cycle), "--vary",
                                     "chassis.mass_kg=1200", "--out", str(out)], capsys)
    assert code == 0, err
    assert printed == f"wrote 1 variant of thesis on short to {tmp_path}/\\xff.csv\n"
    assert len(pd.read_csv(out)) == 1


def test_a_parquet_table_without_pyarrow_is_not_called_a_trace(tmp_path: Path, capsys, monkeypatch) -> None:
    """The batch's --out had been refused as "a Parquet trace"."""
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # an import of it fails, as where it is not installed
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    code, out, err = in_process(["batch", "--vehicle", "thesis", "--cycle", "nycc", "--vary", "chassis.mass_kg=900",
                                 "--out", str(tmp_path / "sweep.parquet")], capsys)
    assert code == 2 and out == "" and "--out: expected a .csv name, or pyarrow installed to write Parquet" in err
    assert "trace" not in err.partition("--out: ")[2] and not (tmp_path / "sweep.parquet").exists()


def test_batch_smooths_a_logged_cycle_as_a_run_does(capsys, short_cycle: Path) -> None:
    code, out, _ = in_process(["batch", "--vehicle", "thesis", "--cycle", str(short_cycle), "--smooth", "2",
                               "--vary", "chassis.mass_kg=1200"], capsys)
    assert code == 0
    smoothed = hevsim.load_cycle(str(short_cycle)).smoothed(2.0)
    one = hevsim.variant("thesis", {"chassis.mass_kg": [1200.0]}, 0)
    assert pd.read_csv(io.StringIO(out)).fuel_g[0] == pytest.approx(
        hevsim.simulate(one, smoothed, trace=False).summary.fuel_g, rel=1e-12)


def test_the_command_line_offers_every_optimiser_and_no_other() -> None:
    from hevsim.cli import STRATEGIES
    from hevsim.optimal import OPTIMISING_STRATEGIES

    assert STRATEGIES == OPTIMISING_STRATEGIES
