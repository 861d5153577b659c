"""Drive cycles: shipped data against published figures, the CSV reader, and DriveCycle operations."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import hevsim
from hevsim.cycles import DriveCycle, concatenate, list_cycles, load_cycle
from hevsim.errors import InputError
from hevsim.units import MPS_PER_KMH, MPS_PER_MPH
from tests.helpers import in_process

EXPECTED_NAMES = [
    "hwfet", "japan_10_15", "la92", "midc", "nedc", "nycc", "sc03", "udds", "us06",
    "wltc_class3a", "wltc_class3b", "wvu_5peak", "wvu_city", "wvu_interstate", "wvu_suburban",
]


# --- shipped cycles -------------------------------------------------------------------------

def test_list_cycles_is_sorted_and_complete() -> None:
    assert list_cycles() == EXPECTED_NAMES


# US EPA, "Dynamometer Drive Schedules": NYCC 1.18 mi, HWFET 10.26 mi, UDDS 7.45 mi.
@pytest.mark.parametrize("name, published_km", [("nycc", 1.898), ("hwfet", 16.51), ("udds", 11.99)])
def test_distance_matches_published(name: str, published_km: float) -> None:
    assert load_cycle(name).distance_m == pytest.approx(published_km * 1000, rel=0.005)


# Durations: UDDS 1369 s (40 CFR 86 Appendix I(a)), HWFET 765 s (40 CFR 600 Appendix I),
# NYCC 598 s (US EPA, Dynamometer Drive Schedules); the files run from 0 s to these times.
@pytest.mark.parametrize("name, seconds", [("nycc", 598), ("hwfet", 765), ("udds", 1369)])
def test_duration_matches_regulation(name: str, seconds: int) -> None:
    cycle = load_cycle(name)
    assert cycle.time_s[0] == 0.0
    assert cycle.duration_s == seconds


@pytest.mark.parametrize("name", EXPECTED_NAMES)
def test_every_shipped_cycle_is_valid(name: str) -> None:
    cycle = load_cycle(name)
    assert cycle.name == name
    assert (np.diff(cycle.time_s) > 0).all()
    assert (cycle.speed_mps >= 0).all() and np.isfinite(cycle.speed_mps).all()
    assert cycle.max_speed_mps > 5.0  # a real trace, not an all-zero file
    assert (cycle.grade == 0).all() and cycle.grade.shape == cycle.time_s.shape


def test_names_are_case_insensitive_and_unknown_names_list_the_choices() -> None:
    assert load_cycle("UDDS").distance_m == load_cycle("udds").distance_m
    with pytest.raises(InputError) as caught:
        load_cycle("ftp99")
    assert str(caught.value).startswith("ftp99: cycle: expected one of hwfet, japan_10_15,")


def test_source_points_file_is_shipped_but_not_a_cycle() -> None:
    data = Path(__file__).parents[2] / "src/hevsim/cycles/data"
    assert (data / "wvu_5peak_source_points.csv").is_file()
    assert (data / "SOURCES.md").is_file()
    with pytest.raises(InputError, match="strictly increasing"):
        load_cycle(data / "wvu_5peak_source_points.csv")


# --- reading user files ---------------------------------------------------------------------

def write(tmp_path: Path, text: str, name: str = "cycle.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_units_are_converted_to_si(tmp_path: Path) -> None:
    si = load_cycle(write(tmp_path, "time_s,speed_mps\n0,0\n1,10\n2,20\n", "si.csv"))
    kmh = load_cycle(write(tmp_path, f"time_s,speed_kmh\n0,0\n1,{10 / MPS_PER_KMH}\n2,72\n", "kmh.csv"))
    kph = load_cycle(write(tmp_path, "time_s,speed_kph\n0,0\n1,36\n2,72\n", "kph.csv"))
    mph = load_cycle(write(tmp_path, f"time_s,speed_mph\n0,0\n1,{10 / MPS_PER_MPH}\n2,"
                                     f"{20 / MPS_PER_MPH}\n", "mph.csv"))
    for other in (kmh, kph, mph):
        np.testing.assert_allclose(other.speed_mps, si.speed_mps, rtol=1e-12)
    assert si.name == "si"


@pytest.mark.parametrize("column, value, fraction", [
    ("grade_percent", "5", 0.05), ("grade", "0.05", 0.05), ("grade_fraction", "-0.1", -0.1)])
def test_grade_columns(tmp_path: Path, column: str, value: str, fraction: float) -> None:
    cycle = load_cycle(write(tmp_path, f"time_s,speed_mps,{column}\n0,0,{value}\n1,1,0\n"))
    assert cycle.grade[0] == pytest.approx(fraction)
    assert cycle.grade[1] == 0.0


def test_reader_tolerates_bom_spaces_and_blank_lines(tmp_path: Path) -> None:
    path = tmp_path / "excel.csv"
    path.write_text("\ufefftime_s , speed_mps\n\n0, 0\n1, 2\n\n", encoding="utf-8")
    np.testing.assert_array_equal(load_cycle(path).speed_mps, [0.0, 2.0])


def test_a_log_creeping_at_its_stops_stands_there(tmp_path: Path) -> None:
    # A logger's 0.01 m/s at the stops had been driven: the Insight ran its engine through each (UDDS, +8 % fuel).
    udds = load_cycle("udds")
    rows = "".join(f"{t:g},{max(float(v), 0.01)!r}\n" for t, v in zip(udds.time_s, udds.speed_mps))
    np.testing.assert_array_equal(load_cycle(write(tmp_path, "time_s,speed_mps\n" + rows)).speed_mps, udds.speed_mps)


BAD_FILES = {  # file text -> the field the error must name
    "": "header",
    "speed_mps\n0\n1\n": "time_s",
    "time_s,grade\n0,0\n1,0\n": "speed",
    "time_s,speed_furlongs\n0,0\n1,1\n": "speed_furlongs",
    "time_min,speed_mps\n0,0\n1,1\n": "time_min",
    "time_s,speed_mps,grade_pct\n0,0,0\n1,1,0\n": "grade_pct",
    "time_s,speed_mps,temperature_c\n0,0,20\n1,1,20\n": "temperature_c",
    "time_s,speed_mps,speed_kmh\n0,0,0\n1,1,3.6\n": "speed",
    "time_s,time_s,speed_mps\n0,0,0\n1,1,1\n": "time_s",
    "time_s,speed_mps,grade,grade_percent\n0,0,0,0\n1,1,0,0\n": "grade",
    "time_s,speed_mps\n0,0\n1,fast\n": "speed_mps (line 3)",
    "time_s,speed_mps\n0,0\nx,1\n": "time_s (line 3)",
    "time_s,speed_mps\n0,0\n1,nan\n": "speed_mps (line 3)",
    "time_s,speed_mps\n0,0\n1,inf\n": "speed_mps (line 3)",
    "time_s,speed_mps\n0,0\n1,-0.5\n": "speed_mps (line 3)",
    "time_s,speed_mps\n0,0\n1,1\n1,2\n": "time_s (line 4)",
    "time_s,speed_mps\n0,0\n2,1\n1,2\n": "time_s (line 4)",
    "time_s,speed_mps\n-1,0\n1,1\n": "time_s (line 2)",
    "time_s,speed_mps\n0,0\n": "rows",
    "time_s,speed_mps\n": "rows",
    "time_s,speed_mps\n0,0\n1\n": "line 3",
    "time_s,speed_mps,grade\n0,0,0\n1,1,0.6\n": "grade (line 3)",
    "time_s,speed_mps,grade_percent\n0,0,-51\n1,1,0\n": "grade_percent (line 2)",
}


@pytest.mark.parametrize("text, field", BAD_FILES.items(), ids=list(BAD_FILES.values()))
def test_bad_input_names_file_and_field_on_one_line(tmp_path: Path, text: str, field: str) -> None:
    path = write(tmp_path, text, "bad_cycle.csv")
    with pytest.raises(InputError) as caught:
        load_cycle(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: {field}: expected ")
    assert "\n" not in message


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.csv"
    with pytest.raises(InputError) as caught:
        load_cycle(str(path))  # a str with a separator is a path, not a cycle name
    assert str(caught.value) == f"{path}: file: expected an existing CSV file, got 'no such file'"


def test_unreadable_file(tmp_path: Path) -> None:
    path = tmp_path / "binary.csv"
    path.write_bytes(b"\xff\xfe\x00bad")
    with pytest.raises(InputError, match=r"binary\.csv: file: expected a readable UTF-8 CSV file"):
        load_cycle(path)


def test_speed_error_lists_accepted_units(tmp_path: Path) -> None:
    with pytest.raises(InputError) as caught:
        load_cycle(write(tmp_path, "time_s,speed_furlongs\n0,0\n1,1\n"))
    assert "speed_mps, speed_kmh, speed_kph, speed_mph" in str(caught.value)


# --- DriveCycle -----------------------------------------------------------------------------

def triangle() -> DriveCycle:
    """0 → 10 m/s in 10 s and back: 100 m in 20 s."""
    return DriveCycle("triangle", np.array([0.0, 10.0, 20.0]), np.array([0.0, 10.0, 0.0]))


def test_properties_and_stats() -> None:
    cycle = triangle()
    assert cycle.stats() == {"name": "triangle", "duration_s": 20.0, "distance_m": 100.0,
                             "mean_speed_mps": 5.0, "max_speed_mps": 10.0, "points": 3}
    assert cycle.speed_at(5.0) == 5.0 and type(cycle.speed_at(5.0)) is float
    assert cycle.speed_at(-3.0) == 0.0 and cycle.speed_at(99.0) == 0.0  # clamped at the ends
    np.testing.assert_array_equal(cycle.speed_at(np.array([2.5, 15.0])), [2.5, 5.0])


def test_arrays_are_read_only_copies() -> None:
    speed = np.array([0.0, 1.0])
    cycle = DriveCycle("c", [0, 1], speed)
    speed[1] = 99.0
    assert cycle.speed_mps[1] == 1.0 and cycle.time_s.dtype == np.float64
    with pytest.raises(ValueError):
        cycle.speed_mps[0] = 5.0


@pytest.mark.parametrize("time, speed", [([0, 0], [0, 1]), ([0, 1], [0, -1]), ([0], [0]),
                                         ([0, 1], [0, np.nan]), ([0, 1, 2], [0, 1]), ([-1, 1], [0, 1])])
def test_constructor_rejects_invalid_arrays(time: list[float], speed: list[float]) -> None:
    with pytest.raises(InputError):
        DriveCycle("c", time, speed)


@pytest.mark.parametrize("name", ["udds", "hwfet", "japan_10_15", "wltc_class3b"])
def test_resample_keeps_distance_and_endpoints(name: str) -> None:
    cycle = load_cycle(name)
    fine = cycle.resample(0.1)
    assert fine.distance_m == pytest.approx(cycle.distance_m, rel=1e-3)
    assert fine.time_s[0] == cycle.time_s[0] and fine.time_s[-1] == cycle.time_s[-1]
    assert fine.time_s.size == round(cycle.duration_s / 0.1) + 1
    np.testing.assert_allclose(np.diff(fine.time_s), 0.1, atol=1e-9)


def test_resample_keeps_an_end_that_rounding_puts_off_grid() -> None:
    # In floats 0.7 / 0.1 = 6.999... and 7 * 0.1 = 0.7000000000000001; the end must still be kept.
    fine = DriveCycle("short", [0.0, 0.7], [1.0, 2.0]).resample(0.1)
    assert fine.time_s.size == 8 and fine.time_s[-1] == 0.7 and fine.speed_mps[-1] == 2.0


def test_resample_stops_before_an_off_grid_end() -> None:
    coarse = triangle().resample(3.0)
    np.testing.assert_allclose(coarse.time_s, [0, 3, 6, 9, 12, 15, 18])
    assert coarse.speed_mps[1] == pytest.approx(3.0)


def test_segment_rebases_time_and_interpolates_ends() -> None:
    part = triangle().segment(5.0, 12.5, "middle")
    np.testing.assert_allclose(part.time_s, [0.0, 5.0, 7.5])
    np.testing.assert_allclose(part.speed_mps, [5.0, 10.0, 7.5])
    assert part.name == "middle"
    with pytest.raises(InputError):
        triangle().segment(15.0, 25.0)


def test_concatenate_builds_ftp75_from_udds() -> None:
    udds = load_cycle("udds")
    ftp = concatenate("ftp75", [udds, udds.segment(0, 505)])
    assert ftp.time_s[udds.time_s.size] == 1370.0  # one 1 s step after the UDDS ends at 1369 s
    assert ftp.duration_s == 1369 + 1 + 505
    assert (np.diff(ftp.time_s) > 0).all()
    # FTP-75 without the soak: 11.04 mi (17.77 km), per the EPA Dynamometer Drive Schedules.
    assert ftp.distance_m == pytest.approx(17.77e3, rel=0.005)
    assert ftp.distance_m == pytest.approx(udds.distance_m + udds.segment(0, 505).distance_m)
    assert DriveCycle.concatenate("x", [udds]).duration_s == udds.duration_s
    with pytest.raises(InputError):
        concatenate("empty", [])


@pytest.mark.parametrize("rows, field", [
    pytest.param("0,0\n1,500\n2,0\n", "speed_mps (at 1 s)", id="implausible-speed"),
    pytest.param("0,0\n0.002,0\n", "time_s", id="shorter-than-the-step"),
])
def test_errors_found_in_a_read_cycle_name_its_file(tmp_path: Path, rows: str, field: str) -> None:
    """Checks made once the file is read, by the cycle or at its resampling to the run's step,
    name the file, not the cycle's name."""
    import hevsim

    path = tmp_path / "mine.csv"
    path.write_text("time_s,speed_mps\n" + rows)
    with pytest.raises(InputError) as error:
        hevsim.simulate("insight2000", path, 1.0, trace=False)
    assert str(error.value).startswith(f"{path}: {field}: ")
    assert error.value.source == str(path)


def test_a_log_that_dropped_out_while_driving_warns(tmp_path: Path, capsys) -> None:
    # UDDS logged with nothing from 300 to 601 s had been driven along a straight line across the gap, 2.3 km
    # further, without a word; a breakpoint's cruise of an hour is a straight line as given.
    udds = load_cycle("udds")
    kept = (udds.time_s <= 300) | (udds.time_s > 600)
    log = write(tmp_path, "time_s,speed_mps\n" + "".join(f"{t:g},{float(v)!r}\n" for t, v in
                                                        zip(udds.time_s[kept], udds.speed_mps[kept])), "log.csv")
    for args in ([], ["--smooth", "1"]):
        code, out, err = in_process(["run", "--vehicle", "fusion2012", "--cycle", str(log), *args], capsys)
        assert code == 0 and out and err.count("\n") == 1
        assert err.startswith(f"hevsim: warning: {log}: time_s: no sample from 300 to 601 s (301 s)")
    cruise = DriveCycle("cruise", [0.0, 20.0, 3620.0, 3640.0], [0.0, 20.0, 20.0, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hevsim.simulate("fusion2012", cruise, trace=False)
    # smoothed from Python, as the command line smooths it, the gap (filled by the smoothing) had gone unsaid
    with pytest.warns(hevsim.CycleGapWarning, match="no sample from 300 to 601 s") as caught:
        load_cycle(log).smoothed(1.0)
    assert caught[0].filename == __file__


def test_a_decimal_comma_is_told_so(tmp_path: Path) -> None:
    # A European export's quoted "12,5" had been told only "expected a number".
    with pytest.raises(InputError, match=r"speed_kmh \(line 3\): expected a number with a decimal point, not a "
                                         r"comma, got '12,5'"):
        load_cycle(write(tmp_path, 'time_s,speed_kmh\n"0","0"\n"1","12,5"\n'))


@pytest.mark.parametrize("separator", [";", "\t"])
def test_a_file_not_separated_by_commas_is_told_so(tmp_path: Path, separator: str) -> None:
    """A spreadsheet's semicolon or tab export reads as one column: the error says what the reader expects."""
    path = tmp_path / "exported.csv"
    path.write_text(f"time_s{separator}speed_mps\n0{separator}0\n10{separator}5\n")
    with pytest.raises(InputError, match="header: expected comma-separated columns such as 'time_s,speed_mps'"):
        load_cycle(path)
