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
from collections.abc import Callable, Sequence
from importlib.resources import files
from pathlib import Path

from hevsim.cycles.drive_cycle import DriveCycle
from hevsim.errors import InputError
from hevsim.units import MPS_PER_KMH, MPS_PER_MPH

# Column name -> factor to SI. The only place where units are converted.
_TIME = {"time_s": 1.0}
_SPEED = {"speed_mps": 1.0, "speed_kmh": MPS_PER_KMH, "speed_kph": MPS_PER_KMH, "speed_mph": MPS_PER_MPH}
_GRADE = {"grade": 1.0, "grade_fraction": 1.0, "grade_percent": 0.01}
_MAX_GRADE = 0.5  # rise/run; steeper than any road, so a larger value means wrong units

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
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or "/" in text or "\\" in text or text.lower().endswith(".csv"):
        path = Path(name_or_path)
        return _cached(path, lambda: _parse(str(path), path.stem, _read(path)))
    name = text.strip().lower()
    if name not in _SHIPPED:
        raise InputError(text, "cycle", "one of " + ", ".join(list_cycles()))
    resource = files("hevsim.cycles") / "data" / _SHIPPED[name]
    return _cached(Path(str(resource)), lambda: _parse(name, name, resource.read_text(encoding="utf-8")))


# path -> (modification time, cycle): a cycle is immutable, so one object serves every caller
# (and keeps its resampled forms, simulate.prepared_cycle) until its file changes.
_LOADED: dict[Path, tuple[int, DriveCycle]] = {}


def _cached(path: Path, parse: Callable[[], DriveCycle]) -> DriveCycle:
    try:
        key, stamp = path.resolve(), path.stat().st_mtime_ns
    except OSError:
        return parse()  # let the reader report the missing or unreadable file
    if key not in _LOADED or _LOADED[key][0] != stamp:
        _LOADED[key] = stamp, parse()
    return _LOADED[key][1]


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8-sig")  # -sig: spreadsheet exports often start with a BOM
    except FileNotFoundError:
        raise InputError(str(path), "file", "an existing CSV file", got="no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(str(path), "file", "a readable UTF-8 CSV file", got=str(error)) from None


def _parse(source: str, name: str, text: str) -> DriveCycle:
    """Check every value, naming its line, then build the cycle in SI units."""
    header, lines, table = _table(source, text)
    time_col, speed_col, grade_col = _columns(source, header)
    columns = dict(zip(header, zip(*table))) if table else {}
    if len(lines) < 2:
        raise InputError(source, "rows", "at least two data rows", got=len(lines))
    time, speed = columns[time_col], columns[speed_col]
    _require(source, time_col, lines[:1], time[:1], lambda t: t >= 0, "time >= 0 s")
    for i in range(1, len(time)):
        if not time[i] > time[i - 1]:
            raise InputError(source, f"{time_col} (line {lines[i]})",
                             f"a time after {time[i - 1]:g} s (strictly increasing)", got=time[i])
    _require(source, speed_col, lines, speed, lambda v: v >= 0, "speed >= 0")
    grade = None
    if grade_col is not None:
        scale = _GRADE[grade_col]
        limit = _MAX_GRADE / scale  # in the column's own unit, so the message matches the file
        _require(source, grade_col, lines, columns[grade_col], lambda g: abs(g) <= limit,
                 f"a grade from {-limit:g} to {limit:g}")
        grade = [g * scale for g in columns[grade_col]]
    return DriveCycle(name, time, [v * _SPEED[speed_col] for v in speed], grade)


def _table(source: str, text: str) -> tuple[list[str], list[int], list[list[float]]]:
    """Header (stripped, lower case), line number of each data row, and the rows as floats."""
    rows = [(number, row) for number, row in enumerate(csv.reader(text.splitlines()), start=1)
            if any(cell.strip() for cell in row)]  # blank lines carry nothing; skip them
    if not rows:
        raise InputError(source, "header", "a header such as 'time_s,speed_mps'", got="an empty file")
    header = [cell.strip().lower() for cell in rows[0][1]]
    table = []
    for number, row in rows[1:]:
        if len(row) != len(header):
            raise InputError(source, f"line {number}", f"{len(header)} values like the header", got=len(row))
        table.append([_number(source, col, number, cell) for col, cell in zip(header, row)])
    return header, [number for number, _ in rows[1:]], table


def _require(source: str, col: str, lines: list[int], values: Sequence[float],
             ok: Callable[[float], bool], expected: str) -> None:
    """Raise for the first value that is not ``ok``, naming its column and line."""
    for number, value in zip(lines, values):
        if not ok(value):
            raise InputError(source, f"{col} (line {number})", expected, got=value)


def _columns(source: str, header: list[str]) -> tuple[str, str, str | None]:
    """Names of the time, speed and (optional) grade columns; every column must be known."""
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
    """A finite float, or an InputError naming the column and the line."""
    try:
        value = float(cell)
    except ValueError:
        raise InputError(source, f"{col} (line {line})", "a number", got=cell) from None
    if not math.isfinite(value):
        raise InputError(source, f"{col} (line {line})", "a finite number", got=cell)
    return value
