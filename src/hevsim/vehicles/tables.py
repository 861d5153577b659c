"""Reading the vehicle's table files (CSV, long format) into the grids the time loop uses."""

from __future__ import annotations

import csv
import functools
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from ..file_stamp import file_stamp
from ..units import N_PER_LBF, RAD_S_PER_RPM


# Physical ranges by the unit a column's name carries: a value past them is a wrong unit or a typo.
UNIT_RANGES = (("rad_s", "a speed", -3000.0, 3000.0), ("_nm", "a torque", -1e5, 1e5), ("g_s", "a fuel rate", 0.0, 1000.0),
               ("_ohm", "a resistance", 0.0, 100.0), ("_v", "a voltage", 0.0, 2000.0))


# No combustion engine converts more of its fuel's heat: the most efficient, large two-stroke
# marine diesels, come to a little over 50 % (light-duty engines, about 40 %).
MAX_BRAKE_EFFICIENCY = 0.6
# Nor does one peak below this: the least efficient production engines peak near 0.25; a map's
# fuel in the wrong unit (mg/s, or g/s × 100) peaked at 0.004 and ran.
MIN_PEAK_BRAKE_EFFICIENCY = 0.1
# Nor does an electric machine's efficiency map peak below this (production machines peak at
# 0.85-0.97); an MG1 map at 1 % ran the power split's battery to a SOC of -1.1.
MIN_PEAK_MACHINE_EFFICIENCY = 0.5
# Nor does a traction battery's module pass less than this into a short circuit, Voc/R (the
# shipped modules: 192 to 1083 A); a resistance in milliohms written as ohms gave the Insight's
# 0.2 A, and it ran, lost 94 % of the charge it drew as heat and read 69 mpg on UDDS.
MIN_SHORT_CIRCUIT_A = 10.0
# How far a fuel map's last speed or torque may fall short of the engine's governed speed or
# full-load peak: a map in rpm converted to rad/s, or a value given to a few digits (5,700 rpm
# is 596.9026 rad/s; the Geo map's column says 596.9).
FUEL_MAP_ROUNDING = 1e-4
# N·m in a lb·ft (a pound-force at a foot, 0.3048 m), and how far a torque in lb·ft beside one in
# N·m may stray from it: ADVISOR's Prius tables convert by 1.356, 0.013 % off.
NM_PER_LBFT = N_PER_LBF * 0.3048
LBFT_ROUNDING = 1e-3
# A fuel map's column of specific fuel consumption (``bsfc_g_per_kWh...``), which the model does
# not read, and how far it may stray from the fuel rate beside it: rounding to three digits.
BSFC_PREFIX = "bsfc_g_per_kwh"
BSFC_ROUNDING = 0.005
# How far below its tables' lowest speed an engine may idle. Below a map's first row a look-up
# holds that row: at the same torque the fuel of a faster engine, a brake efficiency T·ω/(ṁ·LHV)
# lower by ω/ω₀, never above the map's (above its last row the power grows on the held fuel,
# and a map short of the governed speed is refused). ADVISOR's PTC_CONV idles FC_SI41_emis at
# 800 rpm (its vc_idle_spd floor) on a map and torque curve from 998 rpm, 19.8 % below: the held
# row reads 0.154 g/s at idle's 8.4 N·m, against 0.127 g/s along the map's first two rows
# extended (21 % more fuel at idle). An idle further below is refused.
IDLE_BELOW_TABLES = 0.2
# How far a machine map's generating side (its negative torques) may stop short of the torque
# the machine generates at, its motoring curve's mirror: a look-up holds the last column's
# efficiency. ADVISOR's MC_INSIGHT_draft stops at -36 N·m of the -46.5 N·m it generates at below
# 262 rad/s (22.6 % short), and insight2000 regenerates there on UDDS; its motoring side falls
# from 0.713 to 0.598 over the same 10.5 N·m at 52 rad/s, so the held column overstates the
# charge such regeneration gives. A map further short is refused.
GENERATING_MAP_SHORTFALL = 0.25
# The most a gearbox's loss may grow per N·m of output torque: the loop solves
# T_w = N·T_in − T_loss(T_w) by fixed-point iteration (``crank.output_torque``), each pass
# shrinking the error by this slope; a map at 1 % had one of 99 (and lost gigajoules). Shipped
# maps: at most 0.11.
MAX_GEARBOX_LOSS_SLOPE = 0.5
# How far a gearbox loss map reaches in output torque, N·m, either way, once carried on beyond its
# last torques (``extended_in_torque``): further than any car's wheels carry.
FAR_TORQUE_NM = 1.0e5


def unit_range(column: str) -> tuple[str, float, float] | None:
    name = column.lower()
    for token, what, low, high in UNIT_RANGES:
        if token in name if token != "_v" else name.endswith(token):
            return what, low, high
    return None


# A closed-throttle torque column, by either name: the one a user writes, or the one hevsim's
# shipped tables give it (derived from ADVISOR's motoring data, hence its suffix).
CLOSED_THROTTLE = ("closed_throttle_torque_Nm", "closed_throttle_torque_Nm_derived")


def closed_throttle_column(path: Path) -> str:
    """The name a torque-curve file gives its closed-throttle torque (``CLOSED_THROTTLE``); the
    first, for the error to name, where it has neither."""
    columns = read_table(path, ()).columns
    return next((name for name in CLOSED_THROTTLE if name in columns), CLOSED_THROTTLE[0])


def read_table(path: Path, columns: tuple[str, ...]) -> pd.DataFrame:
    """A CSV with at least ``columns``, all finite numbers within their unit's physical range
    (``UNIT_RANGES``); one-line InputError otherwise."""
    try:
        frame = pd.read_csv(path, encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(path, "file", "an existing CSV file") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError) as error:
        raise InputError(path, "file", f"a readable CSV ({str(error).splitlines()[0]})") from None
    if not isinstance(frame.index, pd.RangeIndex):  # rows one value longer: pandas made their first an index
        raise InputError(path, "file", "as many values on each row as the header has columns")
    with open(path, encoding="utf-8-sig", newline="") as file:  # as written: pandas renames a second 'a' 'a.1'
        header = [name.strip() for name in next(csv.reader(file))]
    repeated = [name for i, name in enumerate(header) if name in header[:i]]
    if repeated:
        raise InputError(path, repeated[0], "each column once (this one is given twice)")
    frame = frame.rename(columns=str.strip)  # 'speed_rpm, speed_rad_s': a space after each comma, as a cycle may have
    for column in columns:
        if column not in frame.columns:
            raise InputError(path, column, f"a column named {column!r} (columns needed: {', '.join(columns)})")
        if pd.api.types.is_bool_dtype(frame[column]):  # pandas reads a column of True as booleans, 1.0 as numbers
            raise InputError(path, column, "numbers, not True or False", frame[column].iloc[0])
        values = pd.to_numeric(frame[column], errors="coerce")
        if not np.all(np.isfinite(values)):
            row = int(np.flatnonzero(~np.isfinite(values))[0]) + 2
            raise InputError(path, f"{column} (line {row})", "a finite number", frame[column].iloc[row - 2])
        frame[column] = values.astype(float)
        if (bounds := unit_range(column)) is not None:
            what, low, high = bounds
            require(path, column, frame[column].to_numpy(), f"{what} from {low:g} to {high:g}",
                    frame[column].between(low, high).to_numpy())
    if "speed_rad_s" in columns:  # whatever its capitals: a Speed_RPM edited alone is no less ignored
        for partner in (name for name in frame.columns if name.lower() == "speed_rpm"):
            same_speed_in_rpm(path, frame, partner)
    for column in (name for name in columns if name.lower().endswith("_nm")):
        stem = column.lower().removesuffix("_nm") + "_lbft"
        for partner in (name for name in frame.columns if name.lower().startswith(stem)):
            same_torque_in_lbft(path, frame, column, partner)
    if {"speed_rad_s", "torque_Nm", "fuel_rate_g_s"} <= set(columns):
        for column in (name for name in frame.columns if name.lower().startswith(BSFC_PREFIX)):
            same_fuel_as_bsfc(path, frame, column)
    return frame


def same_speed_in_rpm(path: Path, frame: pd.DataFrame, column: str) -> None:
    """A table's speed_rpm (``column``), where it gives one beside speed_rad_s (which the model
    reads), the same speed within half an rpm (a speed rounded to whole rpm) or ``FUEL_MAP_ROUNDING``
    of it: a speed edited in rpm alone had been ignored without a word."""
    rpm = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
    rad_s = frame["speed_rad_s"].to_numpy()
    off = ~(np.abs(rpm * RAD_S_PER_RPM - rad_s) <= 0.5 * RAD_S_PER_RPM + FUEL_MAP_ROUNDING * np.abs(rad_s))
    first_disagreement(path, frame, column, off, lambda row: f"the speed of speed_rad_s beside it, {rad_s[row]:g} "
                       f"rad/s = {rad_s[row] / RAD_S_PER_RPM:.6g} rpm (the model reads speed_rad_s: edit both)")


def same_torque_in_lbft(path: Path, frame: pd.DataFrame, column: str, partner: str) -> None:
    """A torque in lb·ft (``partner``: ``max_torque_lbft_as_in_source``, the unit of ADVISOR's
    Prius tables) beside the one in N·m the model reads (``column``), the same torque within a
    twentieth of a lb·ft (a tenth, rounded) or ``LBFT_ROUNDING`` of it: one edited alone had been
    ignored without a word."""
    lbft = pd.to_numeric(frame[partner], errors="coerce").to_numpy(dtype=float)
    nm = frame[column].to_numpy()
    off = ~(np.abs(lbft * NM_PER_LBFT - nm) <= (0.05 + LBFT_ROUNDING * np.abs(lbft)) * NM_PER_LBFT)
    first_disagreement(path, frame, partner, off, lambda row: f"the torque of {column} beside it, {nm[row]:g} N·m = "
                       f"{nm[row] / NM_PER_LBFT:.6g} lb·ft (the model reads {column}: edit both)")


def same_fuel_as_bsfc(path: Path, frame: pd.DataFrame, column: str) -> None:
    """A fuel map's specific fuel consumption in g/kWh, where it gives one beside fuel_rate_g_s
    (which the model reads), the same fuel within ``BSFC_ROUNDING`` at every cell where the engine
    gives power: the Geo map's, the unit its source gives, edited alone had been ignored without a word."""
    bsfc = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
    power_kw = frame["speed_rad_s"].to_numpy() * frame["torque_Nm"].to_numpy() / 1000.0
    with np.errstate(divide="ignore", invalid="ignore"):
        implied = frame["fuel_rate_g_s"].to_numpy() * 3600.0 / power_kw
    off = (power_kw > 0.0) & ~(np.abs(bsfc - implied) <= BSFC_ROUNDING * np.abs(implied))
    fuel = frame["fuel_rate_g_s"].to_numpy()
    first_disagreement(path, frame, column, off, lambda row: f"the fuel rate of fuel_rate_g_s beside it, "
                       f"{fuel[row]:g} g/s at {power_kw[row]:.6g} kW = {implied[row]:.6g} g/kWh (the model reads "
                       "fuel_rate_g_s: edit both)")


def first_disagreement(path: Path, frame: pd.DataFrame, column: str, off: np.ndarray, expected) -> None:
    """InputError naming the first row of ``column``, a second unit's copy of a column the model
    reads, where ``off``; ``expected(row)`` says what it should read there."""
    if off.any():
        row = int(np.flatnonzero(off)[0])
        given = frame[column].iloc[row]
        raise InputError(path, f"{column} (line {row + 2})", expected(row),
                         given.item() if isinstance(given, np.generic) else given)


def require(path: Path, column: str, values: np.ndarray, expected: str, ok: np.ndarray) -> None:
    """InputError naming the first value of ``column`` that breaks a physical range."""
    if not np.all(ok):
        bad = np.asarray(values)[~np.asarray(ok)].flat[0]
        raise InputError(path, column, expected, float(bad))


def increasing_grid(path: Path, column: str, values: np.ndarray) -> np.ndarray:
    grid = np.unique(values)
    if grid.size < 2:
        raise InputError(path, column, "at least two distinct grid values")
    return grid


def by_file(read):
    """``read(path, ...)`` remembered per file, its stamp and the arguments: the vehicles of
    a study or a sweep share their tables, and pivoting a map costs more than the rest of a load.
    Each caller gets its own copies."""
    memo: dict = {}

    @functools.wraps(read)
    def remembered(path: Path, *args, **kwargs) -> tuple[np.ndarray, ...]:
        try:
            key = (Path(path).resolve(), file_stamp(path), args, tuple(sorted(kwargs.items())))
        except OSError:
            return read(path, *args, **kwargs)  # let the reader report the missing file
        if key not in memo:
            memo[key] = read(path, *args, **kwargs)
        return tuple(array.copy() for array in memo[key])

    return remembered


@by_file
def curve(path: Path, x: str, ys: tuple[str, ...]) -> tuple[np.ndarray, ...]:
    """A 1-D table: strictly increasing ``x`` and one or more ``ys``."""
    frame = read_table(path, (x, *ys))
    grid = frame[x].to_numpy()
    if grid.size < 2 or np.any(np.diff(grid) <= 0.0):
        raise InputError(path, x, "at least two strictly increasing values")
    return (grid, *(frame[y].to_numpy() for y in ys))


@by_file
def grid_map(path: Path, x: str, y: str, value: str, *, by: str | None = None) -> tuple[np.ndarray, ...]:
    """A long-format 2-D table on a full grid: (x grid, y grid, table[x, y]); with ``by`` a
    stack of such tables, one per value of ``by`` (table[by, x, y])."""
    frame = read_table(path, (x, y, value) + ((by,) if by else ()))
    x_grid = increasing_grid(path, x, frame[x].to_numpy())
    y_grid = increasing_grid(path, y, frame[y].to_numpy())
    if by is not None:
        require(path, by, frame[by].to_numpy(), "whole numbers", frame[by].to_numpy() % 1.0 == 0.0)
        labels = np.unique(frame[by])
        if not np.array_equal(labels, np.arange(1, labels.size + 1)):  # -1..-5 had run as 5..1, reversed
            raise InputError(path, by, f"pages numbered 1 to {labels.size}", [int(b) for b in labels])
    pages = [frame] if by is None else [frame[frame[by] == b] for b in np.unique(frame[by])]
    tables = []
    for page in pages:
        twice = page.duplicated([x, y]).to_numpy()
        if twice.any():  # which of its values was meant cannot be told
            row = page.iloc[int(np.flatnonzero(twice)[0])]
            raise InputError(path, f"({x}, {y})", "each grid point once", (float(row[x]), float(row[y])))
        table = page.pivot_table(index=x, columns=y, values=value, aggfunc="first")
        table = table.reindex(index=x_grid, columns=y_grid)
        if table.isna().to_numpy().any():
            raise InputError(path, value, f"a value at every ({x}, {y}) grid point")
        tables.append(table.to_numpy())
    stack = np.stack(tables)
    return x_grid, y_grid, stack[0] if by is None else stack


def plausible_fuel_map(path: Path, speed_rad_s: np.ndarray, torque_nm: np.ndarray, fuel_g_s: np.ndarray,
                       lhv_j_per_g: float, believed: np.ndarray | bool = True) -> None:
    """A fuel map's engine burns fuel where it gives torque, at a brake efficiency T·ω/(ṁ·LHV) no
    combustion engine comes near beyond ``MAX_BRAKE_EFFICIENCY``, in every cell but those a
    caller replaces (``believed`` False), peaking at ``MIN_PEAK_BRAKE_EFFICIENCY`` at least:
    one-line InputError otherwise (a map of zeros had raised a traceback, a map of 1e-4 g/s ran
    an engine 13,398 times too good)."""
    efficiency = np.where(believed, node_brake_efficiency(speed_rad_s, torque_nm, fuel_g_s, lhv_j_per_g), 0.0)
    if not np.any(np.isfinite(efficiency) & (efficiency > 0.0)):
        raise InputError(path, "fuel_rate_g_s", "some fuel burnt where the engine gives torque")
    require(path, "fuel_rate_g_s", fuel_g_s, f"fuel rates whose brake efficiency T·ω/(ṁ·LHV) is at most "
            f"{MAX_BRAKE_EFFICIENCY:.0%} (this map's best: {np.max(efficiency):.3g})",
            efficiency <= MAX_BRAKE_EFFICIENCY)
    best = float(np.max(efficiency[np.isfinite(efficiency)]))
    if best < MIN_PEAK_BRAKE_EFFICIENCY:
        raise InputError(path, "fuel_rate_g_s", f"fuel rates at which the engine's best brake efficiency "
                         f"T·ω/(ṁ·LHV) is at least {MIN_PEAK_BRAKE_EFFICIENCY:.0%} (grams per second?)", round(best, 4))


def fuel_map_reaches_full_load(path: Path, torque_nm: np.ndarray, full_load_nm: np.ndarray) -> None:
    """A fuel map whose torques reach the engine's full-load curve: above its last torque a
    look-up extends its last two columns, with no bound on the efficiency that gives (a map of
    7.6 and 15.2 N·m had run the Insight at 191 % brake efficiency over US06, 318 mpg)."""
    most = float(np.max(full_load_nm))
    if torque_nm[-1] < most * (1.0 - FUEL_MAP_ROUNDING):
        raise InputError(path, "torque_Nm", f"torques up to the full-load curve's {most:.7g} N·m",
                         float(torque_nm[-1]))


def axis_covers(path: Path | str, column: str, axis: np.ndarray, low: float, high: float, needed: str,
                low_allowance: float = 0.0) -> None:
    """A table's ``axis`` (its knots, increasing) from at most ``low`` to at least ``high``, within a
    map's rounding (``FUEL_MAP_ROUNDING`` of the range's size) and ``low_allowance`` (how far, in
    the axis's unit, its first value may lie above ``low``): beyond its axis a look-up holds the
    edge value, which the model would read as data. InputError naming the range needed
    (``needed`` says what sets it) and the range given otherwise."""
    slack = FUEL_MAP_ROUNDING * max(abs(low), abs(high))
    first, last = float(axis[0]), float(axis[-1])
    if first > low + slack + low_allowance or last < high - slack:
        raise InputError(path, column, f"values from at most {low:.7g} to at least {high:.7g} ({needed}; beyond its "
                         f"values a look-up holds the edge)", (float(f"{first:.7g}"), float(f"{last:.7g}")))


def plausible_machine_map(path: Path, efficiency: np.ndarray) -> None:
    """An electric machine's efficiency map: values in (0, 1], peaking at
    ``MIN_PEAK_MACHINE_EFFICIENCY`` at least (a fraction, not percent)."""
    require(path, "efficiency", efficiency, "values in (0, 1]", (efficiency > 0.0) & (efficiency <= 1.0))
    best = float(np.max(efficiency))
    if best < MIN_PEAK_MACHINE_EFFICIENCY:
        raise InputError(path, "efficiency", f"a machine whose best efficiency is at least "
                                             f"{MIN_PEAK_MACHINE_EFFICIENCY:.0%} (a fraction of 1)", best)


def node_brake_efficiency(speed_rad_s: np.ndarray, torque_nm: np.ndarray, fuel_g_s: np.ndarray,
                          lhv_j_per_g: float) -> np.ndarray:
    """T·ω/(ṁ·LHV) at each node of a fuel map [speed, torque]: 0 where the engine gives no
    torque (or stands), inf where it gives torque on no fuel."""
    speed, torque = np.meshgrid(speed_rad_s, torque_nm, indexing="ij")
    firing = (torque > 0.0) & (speed > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(firing, torque * speed / (fuel_g_s * lhv_j_per_g), 0.0)


def gearbox_loss_from_efficiency(torque_nm: np.ndarray, efficiency: np.ndarray, path: Path | str = "gearbox map"
                                 ) -> np.ndarray:
    """Loss torque at the wheel side, N·m, from an ADVISOR-style efficiency map [gear, speed, torque].

    ADVISOR's convention: driving (T > 0) needs an input T/η, so the loss is T·(1/η − 1);
    braking (T < 0) delivers |T|·η, so the loss is |T|·(1 − η). Cells at exactly 0 or 1 are
    the map's clipped placeholders (a loss larger than the torque, or a loss model gone
    negative at crawling speed); they are filled from their row by linear interpolation in
    torque, and rows with too few valid cells from the nearest valid speeds. The loss may grow
    by at most ``MAX_GEARBOX_LOSS_SLOPE`` per N·m (``gearbox_loss_grows_slowly``), and the map
    gives braking torques (``gearbox_map_brakes``).
    """
    gearbox_map_brakes(path, torque_nm)
    with np.errstate(divide="ignore", invalid="ignore"):
        loss = np.where(torque_nm > 0.0, torque_nm * (1.0 / efficiency - 1.0), -torque_nm * (1.0 - efficiency))
    loss = np.where((efficiency > 0.0) & (efficiency < 1.0), loss, np.nan)
    for gear, gear_loss in enumerate(loss, start=1):
        rows_ok = []
        for row in gear_loss:
            ok = np.isfinite(row)
            if ok.sum() >= 2:
                row[:] = np.interp(torque_nm, torque_nm[ok], row[ok])
            rows_ok.append(ok.sum() >= 2)
        rows_ok = np.array(rows_ok)
        if not rows_ok.any():
            raise InputError(path, f"efficiency (gear {gear})",
                             "at least two cells strictly between 0 and 1 at some speed")
        index = np.arange(gear_loss.shape[0])
        for j in range(gear_loss.shape[1]):
            gear_loss[:, j] = np.interp(index, index[rows_ok], gear_loss[rows_ok, j])
    gearbox_loss_grows_slowly(path, torque_nm, loss)
    return loss


def gearbox_map_brakes(path: Path | str, torque_nm: np.ndarray) -> None:
    """A gearbox map with torques below 0: regeneration drives the gearbox from the wheels, and
    below a map's first torque its loss is carried on along its first cells' line, never falling
    (``extended_in_torque``): a map of driving torques alone held its loss at its first cell's for
    every braking torque, the gearbox passing a braking torque of any size at no more loss."""
    if torque_nm[0] >= 0.0:
        raise InputError(path, "output_torque_Nm", "torques below 0 as well as above (regeneration drives it from the "
                         "wheels; or give a constant efficiency)", float(torque_nm[0]))


def gearbox_loss_grows_slowly(path: Path, torque_nm: np.ndarray, loss_nm: np.ndarray) -> None:
    """A gearbox loss map [gear, speed, torque] whose loss grows by at most
    ``MAX_GEARBOX_LOSS_SLOPE`` N·m per N·m of output torque (a marginal efficiency of 2/3 or more)."""
    if torque_nm.size < 2:
        return
    slope = float(np.max(np.abs(np.diff(loss_nm, axis=-1)) / np.diff(torque_nm)))
    if slope > MAX_GEARBOX_LOSS_SLOPE:
        raise InputError(path, "efficiency", f"a loss that grows by at most {MAX_GEARBOX_LOSS_SLOPE:g} N·m per N·m "
                                             f"of output torque (a gearbox passes most of each extra N·m)",
                         round(slope, 3))


def extended_in_torque(torque_nm: np.ndarray, loss_nm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A gearbox loss map [gear, speed, torque] carried on to ±``FAR_TORQUE_NM`` of output torque,
    each speed's loss along the line of its last cell at that end, never falling: (torques, loss).

    A look-up holds a map's edge value, and a loss held there stops growing: the gearbox would
    pass each N·m beyond the map whole. The shipped maps stop at ±700 N·m (ADVISOR's TX_5SPD and
    the Insight's) and ±1,000 N·m (TX_1SPD), where first gear or the series car's reduction
    carries up to 1,088 to 1,809 N·m. ADVISOR's tx_eff_mapper made them from a loss model linear
    in torque at each speed (VW's coefficients: TX_5SPD's loss grows 10.31 N·m per 200 N·m from
    300 to 500 and from 500 to 700 N·m at 6 rad/s), so the line of the last cell is that model's,
    and bilinear look-up along the added cell gives it exactly, whatever the speed."""
    if torque_nm.size < 2:
        return torque_nm, loss_nm
    rising = np.maximum((loss_nm[..., -1] - loss_nm[..., -2]) / (torque_nm[-1] - torque_nm[-2]), 0.0)
    falling = np.maximum((loss_nm[..., 0] - loss_nm[..., 1]) / (torque_nm[1] - torque_nm[0]), 0.0)
    low, high = min(-FAR_TORQUE_NM, torque_nm[0] - 1.0), max(FAR_TORQUE_NM, torque_nm[-1] + 1.0)
    below = loss_nm[..., 0] + falling * (torque_nm[0] - low)
    above = loss_nm[..., -1] + rising * (high - torque_nm[-1])
    return (np.concatenate([[low], torque_nm, [high]]),
            np.concatenate([below[..., None], loss_nm, above[..., None]], axis=-1))


def constant_gearbox_loss(efficiency: float, gears: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A constant efficiency η as a loss map: T_loss = (1 − η)·|T|, exact under bilinear look-up."""
    speed = np.array([0.0, 1.0e4])
    torque = np.array([-FAR_TORQUE_NM, 0.0, FAR_TORQUE_NM])
    page = np.tile((1.0 - efficiency) * np.abs(torque), (2, 1))
    return speed, torque, np.tile(page, (gears, 1, 1))
