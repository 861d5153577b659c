"""Reading drive cycles from CSV: the shipped standard cycles by name, or a user file by path.

The header states the units; the columns are
  time_s                                         time in s, >= 0, strictly increasing (required)
  speed_mps, speed_kmh, speed_kph or speed_mph   speed, >= 0 (exactly one)
  grade, grade_fraction or grade_percent         road grade, rise/run or %, within +-0.5 (optional)
Any other column is an error, so that a misspelt column is never silently ignored.
"""

from __future__ import annotations

import csv
import math
import os
from array import array
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import cache
from importlib.resources import files
from pathlib import Path

import numpy as np
import pandas as pd

from hevsim.cycles.drive_cycle import DriveCycle, moment
from hevsim.errors import ARGUMENT, InputError, bare_name_hint, check_path_name, text_of
from hevsim.file_stamp import file_stamp
from hevsim.limits import MAX_GRADE
from hevsim.units import MPS_PER_KMH, MPS_PER_MPH

# Column name -> factor to SI. The only place where units are converted.
_TIME = {"time_s": 1.0}
_SPEED = {"speed_mps": 1.0, "speed_kmh": MPS_PER_KMH, "speed_kph": MPS_PER_KMH, "speed_mph": MPS_PER_MPH}
_GRADE = {"grade": 1.0, "grade_fraction": 1.0, "grade_percent": 0.01}
# A logged speed below 2 cm/s is a sensor's offset at rest, not driving: a logger's 0.01 m/s at the
# stops had kept the Insight's engine running through each (UDDS, 8 % more fuel). The shipped
# cycles' least speed is 0.1 mph, 0.045 m/s.
STANDSTILL_MPS = 0.02

# Shipped cycle name -> file in data/. wvu_5peak_source_points.csv is shipped but not listed:
# five of its times repeat (speed steps), which a DriveCycle forbids; wvu_5peak is its 1 Hz form.
_SHIPPED = {name: f"{name}.csv" for name in (
    "nycc", "hwfet", "udds", "us06", "sc03", "la92", "wvu_5peak", "wvu_city", "wvu_suburban",
    "wvu_interstate", "wltc_class3a", "wltc_class3b", "nedc", "midc")}
_SHIPPED["japan_10_15"] = "japan_10_15_breakpoints.csv"  # breakpoints, linear in between


def list_cycles() -> list[str]:
    """Names of the shipped cycles, sorted."""
    return sorted(_SHIPPED)


def load_cycle(name_or_path: str | Path) -> DriveCycle:
    """A shipped cycle by bare name (e.g. ``"udds"``), or a user CSV by path.

    A ``str`` with no path separator and no ``.csv`` suffix is a name; anything else is a path.
    Raises ``InputError`` naming the file, the column and what was expected.
    """
    source, name, path = _located(name_or_path)
    return _cached(path, lambda: _parse(source, name, path))


def cycle_path(name_or_path: str | Path) -> Path:
    """The file ``load_cycle`` reads for ``name_or_path``: a shipped cycle's own, or the path given."""
    return _located(name_or_path)[2]


def _located(name_or_path: str | Path) -> tuple[str, str, Path]:
    """(the source errors name, the cycle's name, its file) of a shipped name or a path."""
    if not isinstance(name_or_path, str | os.PathLike):
        raise InputError(ARGUMENT, "cycle", "a DriveCycle, a shipped cycle's name or the path of a cycle CSV",
                         type(name_or_path).__name__)
    text = str(name_or_path)
    if isinstance(name_or_path, os.PathLike) or "/" in text or "\\" in text or text.lower().endswith(".csv"):
        path = Path(name_or_path)
        check_path_name(path)
        return str(path), text_of(path.stem), path
    name = text.strip().lower()
    if not name:  # a blank name (an unset shell variable) has no name for the error to begin with
        raise InputError(ARGUMENT, "cycle", "a shipped cycle's name (one of " + ", ".join(list_cycles()) +
                         ") or the path of a cycle CSV", text)
    if name not in _SHIPPED:
        raise InputError(text, "cycle", "one of " + ", ".join(list_cycles()) + bare_name_hint(text, ".csv"))
    return name, name, _shipped_data() / _SHIPPED[name]


@cache
def _shipped_data() -> Path:
    """The folder of the shipped cycles (found once: importlib's look-up costs every run by name)."""
    return Path(str(files("hevsim.cycles") / "data"))


# absolute path -> (file_stamp, cycle): a cycle is immutable, so one object serves every caller
# (and keeps its resampled forms, simulate.prepared_cycle) until its file changes. (The
# absolute path, not the resolved one, as for vehicles: vehicles.loader._LOADED.)
_LOADED: dict[str, tuple[tuple[int, int, int], DriveCycle]] = {}


def _cached(path: Path, parse: Callable[[], DriveCycle]) -> DriveCycle:
    try:
        key, stamp = os.path.abspath(path), file_stamp(path)
    except OSError:
        return parse()  # let the reader report the missing or unreadable file
    if key not in _LOADED or _LOADED[key][0] != stamp:
        _LOADED[key] = stamp, parse()
    return _LOADED[key][1]


def _parse(source: str, name: str, path: Path) -> DriveCycle:
    """Read and check every value, then build the cycle in SI units. A well-formed file is read
    by pandas' C parser, column-wise (a 10-million-row file in seconds); any other is read row
    by row, which names the line of the first bad value."""
    header = _header(source, path)
    time_col, speed_col, grade_col = _columns(source, header)
    columns = _fast_columns(path, header)
    if columns is None or not _valid(columns, time_col, speed_col, grade_col):
        columns = _checked_rows(source, path, header, time_col, speed_col, grade_col)
    grade = None if grade_col is None else columns[grade_col] * _GRADE[grade_col]
    speed = columns[speed_col] * _SPEED[speed_col]
    speed[speed < STANDSTILL_MPS] = 0.0
    return DriveCycle(name, columns[time_col], speed, grade, source)


@contextmanager
def _reading(source: str, path: Path) -> Iterator[csv.reader]:
    """``path`` as CSV rows; file and encoding errors, and csv's own (a cell over its field size
    limit), as InputError naming the line."""
    reader = None
    try:
        if path.exists() and not path.is_file():  # a device or a pipe: /dev/zero is one endless line
            raise InputError(source, "file", "a regular CSV file", got="not a regular file")
        with open(path, encoding="utf-8-sig", newline="") as file:  # -sig: spreadsheet exports often start with a BOM
            reader = csv.reader(_bounded_lines(source, file))
            yield reader
    except FileNotFoundError:
        raise InputError(source, "file", "an existing CSV file", got="no such file") from None
    except csv.Error as error:
        raise InputError(source, f"line {reader.line_num}", f"a well-formed CSV row ({error})") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(source, "file", "a readable UTF-8 CSV file", got=str(error)) from None


MAX_LINE_CHARS = 1 << 20  # a cycle's row is a few dozen characters; a file with no line ends is no cycle


def _bounded_lines(source: str, file) -> Iterator[str]:
    """The file's lines, each read no further than ``MAX_LINE_CHARS`` (a file without line ends
    would otherwise be read whole into one line); longer is an InputError naming the line."""
    number = 0
    while line := file.readline(MAX_LINE_CHARS):
        number += 1
        if len(line) == MAX_LINE_CHARS and not line.endswith(("\n", "\r")):
            raise InputError(source, f"line {number}", f"a row of at most {MAX_LINE_CHARS:,} characters")
        yield line


def _blank(row: list[str]) -> bool:
    return not any(cell.strip() for cell in row)  # blank lines carry nothing; skip them


def _header(source: str, path: Path) -> list[str]:
    """The first non-blank row, stripped and in lower case."""
    with _reading(source, path) as reader:
        for row in reader:
            if not _blank(row):
                return [cell.strip().lower() for cell in row]
    raise InputError(source, "header", "a header such as 'time_s,speed_mps'", got="an empty file")


def _fast_columns(path: Path, header: list[str]) -> dict[str, np.ndarray] | None:
    """Every column as a float array, if pandas' C parser reads the file as the header says;
    None for anything it reads otherwise (the rows are then read one by one)."""
    try:
        frame = pd.read_csv(path, encoding="utf-8-sig", dtype=np.float64, engine="c", skipinitialspace=True,
                            na_filter=False)
    except (ValueError, OverflowError, OSError, pd.errors.ParserError, pd.errors.EmptyDataError):
        return None
    # rows one value longer than the header: pandas takes their first column as the index, silently
    if [str(col).strip().lower() for col in frame.columns] != header or not isinstance(frame.index, pd.RangeIndex):
        return None
    return {col: frame.iloc[:, i].to_numpy() for i, col in enumerate(header)}


def _valid(columns: dict[str, np.ndarray], time_col: str, speed_col: str, grade_col: str | None) -> bool:
    """Whether the columns pass every check ``_checked_rows`` makes."""
    time, speed = columns[time_col], columns[speed_col]
    finite = all(np.isfinite(values).all() for values in columns.values())
    grade_ok = grade_col is None or bool((np.abs(columns[grade_col]) <= MAX_GRADE / _GRADE[grade_col]).all())
    return (finite and time.size >= 2 and time[0] >= 0 and bool((np.diff(time) > 0).all())
            and bool((speed >= 0).all()) and grade_ok)


def _checked_rows(source: str, path: Path, header: list[str], time_col: str, speed_col: str,
                  grade_col: str | None) -> dict[str, np.ndarray]:
    """The columns, read row by row: the first bad value raises InputError naming its line."""
    values = {col: array("d") for col in header}  # floats, not a Python object per value
    grade_limit = None if grade_col is None else MAX_GRADE / _GRADE[grade_col]
    rows = 0
    with _reading(source, path) as reader:
        rows_of_file = (row for row in reader if not _blank(row))
        next(rows_of_file)  # the header
        for row in rows_of_file:
            line = reader.line_num
            if len(row) != len(header):
                raise InputError(source, f"line {line}", f"{len(header)} values like the header", got=len(row))
            for col, cell in zip(header, row):
                values[col].append(_number(source, col, line, cell))
            time, speed = values[time_col], values[speed_col]
            if rows == 0 and not time[0] >= 0:
                raise InputError(source, f"{time_col} (line {line})", "time >= 0 s", got=time[0])
            if rows > 0 and not time[-1] > time[-2]:
                raise InputError(source, f"{time_col} (line {line})",
                                 f"a time after {moment(time[-2])} s (strictly increasing)", got=time[-1])
            if not speed[-1] >= 0:
                raise InputError(source, f"{speed_col} (line {line})", "speed >= 0", got=speed[-1])
            if grade_limit is not None and not abs(values[grade_col][-1]) <= grade_limit:
                raise InputError(source, f"{grade_col} (line {line})",
                                 f"a grade from {-grade_limit:g} to {grade_limit:g}", got=values[grade_col][-1])
            rows += 1
    if rows < 2:
        raise InputError(source, "rows", "at least two data rows", got=rows)
    return {col: np.frombuffer(column, dtype=np.float64) for col, column in values.items()}


def _columns(source: str, header: list[str]) -> tuple[str, str, str | None]:
    """Names of the time, speed and (optional) grade columns; every column must be known."""
    if len(header) == 1 and any(mark in header[0] for mark in ";\t|"):
        raise InputError(source, "header", "comma-separated columns such as 'time_s,speed_mps'", got=header[0])
    for i, col in enumerate(header):
        if col in _TIME or col in _SPEED or col in _GRADE:
            if header.count(col) > 1:
                raise InputError(source, col, "each column once", got=f"{header.count(col)} times")
        elif col.startswith("time"):
            raise InputError(source, col, "time in seconds, column time_s")
        elif col.startswith("speed"):
            raise InputError(source, col, "a speed unit: " + ", ".join(_SPEED))
        elif col.startswith("grade"):
            raise InputError(source, col, "a grade column: " + ", ".join(_GRADE))
        else:
            raise InputError(source, col or f"column {i + 1}",
                             "only the columns time_s, one speed column and an optional grade column")
    speeds = [col for col in header if col in _SPEED]
    grades = [col for col in header if col in _GRADE]
    if "time_s" not in header:
        raise InputError(source, "time_s", "a time column time_s (seconds)", got=",".join(header))
    if len(speeds) != 1:
        raise InputError(source, "speed", "exactly one speed column: " + ", ".join(_SPEED),
                         got=",".join(header))
    if len(grades) > 1:
        raise InputError(source, "grade", "at most one grade column", got=",".join(grades))
    return "time_s", speeds[0], grades[0] if grades else None


def _number(source: str, col: str, line: int, cell: str) -> float:
    """A finite float, or an InputError naming the column and the line. Python's own digit
    grouping ("1_000") and other scripts' digits ("١") are no CSV number: a spreadsheet would
    not read them."""
    try:
        if "_" in cell or not cell.isascii():
            raise ValueError(cell)
        value = float(cell)
    except ValueError:
        raise InputError(source, f"{col} (line {line})", _a_number_unlike(cell), got=cell) from None
    if not math.isfinite(value):
        raise InputError(source, f"{col} (line {line})", "a finite number", got=cell)
    return value


def _a_number_unlike(cell: str) -> str:
    """What a cell that is no number was expected to be; a European spreadsheet's decimal comma
    ("12,5", a cell of its own only when quoted) is told apart."""
    digits = cell.strip().lstrip("+-")
    whole, comma, fraction = digits.partition(",")
    if comma and whole.isdigit() and fraction.isdigit() and fraction.isascii() and whole.isascii():
        return "a number with a decimal point, not a comma"
    return "a number"
