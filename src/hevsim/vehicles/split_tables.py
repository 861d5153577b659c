"""The power split's tables: the engine's fuel map masked to where the engine can run, its
best-efficiency line, and MG1's curve and map (ADVISOR's generator layout)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..components import engine
from ..components.interpolation import grid
from ..errors import InputError
from . import tables

LINE_SPEEDS = 241   # engine speeds tried for each power of the line
LINE_POWERS = 81    # powers of the line, from 0 to the torque curve's most


def engine_curves(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(speed rad/s, full-load torque N·m ≥ 0, closed-throttle torque N·m ≤ 0)."""
    closed_column = tables.closed_throttle_column(path)
    speed, full_load, closed = tables.curve(path, "speed_rad_s", ("max_torque_Nm", closed_column))
    tables.require(path, "max_torque_Nm", full_load, "values ≥ 0", full_load >= 0.0)
    tables.require(path, closed_column, closed, "values ≤ 0 (a drag torque)", closed <= 0.0)
    return speed, full_load, closed


def unreachable_cells(torque_nm: np.ndarray, fuel_g_s: np.ndarray, full_load_nm: np.ndarray) -> np.ndarray:
    """[speed, torque] True where the engine cannot run or the map cannot be believed: above the
    full-load torque at that speed, or on a plateau, a run of cells whose fuel rate stops rising
    while the torque rises (the source's model output capped at full load: such a cell reads an
    efficiency the engine cannot have, 0.475 on FC_PRIUS_JPN)."""
    above = torque_nm[None, :] > full_load_nm[:, None] * (1.0 + 1e-9)
    flat = np.zeros_like(above)
    not_rising = np.diff(fuel_g_s, axis=1) <= 0.0
    flat[:, 1:] |= not_rising    # no more fuel than the cell below it
    flat[:, :-1] |= not_rising   # the first cell of such a run
    return above | flat


def masked_fuel_map(path: Path, curve_speed: np.ndarray, full_load_nm: np.ndarray,
                    lhv_j_per_g: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(speed grid, torque grid, fuel g/s [speed, torque]) with every ``unreachable_cells`` cell
    replaced by the fuel rate that gives the brake efficiency of the last believable cell of its
    speed row, ṁ = T·ω/(η_last·LHV): bilinear look-up between a good cell and a masked one then
    never reads an efficiency above the good cells', and the engine never runs above its curve."""
    speed, torque, fuel = tables.grid_map(path, "speed_rad_s", "torque_Nm", "fuel_rate_g_s")
    tables.require(path, "fuel_rate_g_s", fuel, "values ≥ 0", fuel >= 0.0)
    bad = unreachable_cells(torque, fuel, np.interp(speed, curve_speed, full_load_nm))
    tables.plausible_fuel_map(path, speed, torque, fuel, lhv_j_per_g, believed=~bad)
    fuel = fuel.copy()
    for i, row_bad in enumerate(bad):
        good = np.flatnonzero(~row_bad & (torque > 0.0))
        if good.size < 2:
            raise InputError(path, "fuel_rate_g_s", f"at least two rising cells below the torque curve at "
                                                    f"{speed[i]:.6g} rad/s")
        last = good[-1]
        efficiency = torque[last] * speed[i] / (fuel[i, last] * lhv_j_per_g)
        fuel[i, row_bad] = torque[row_bad] * speed[i] / (efficiency * lhv_j_per_g)
    return speed, torque, fuel


def best_efficiency_line(curve_speed: np.ndarray, full_load_nm: np.ndarray, fuel_speed: np.ndarray,
                         fuel_torque: np.ndarray, fuel_g_s: np.ndarray, idle_rad_s: float,
                         max_rad_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(power W, engine speed rad/s): for each power, the speed between idle and the governed
    speed that burns the least fuel at T = P/ω ≤ T_max(ω) on the masked map; the speeds then
    made non-decreasing in power (a line the engine can follow without jumping back). A torque
    within rounding of the curve is on it: the last power, the curve's most, divided by the speed
    that gives it can land an ulp above the curve there, leaving no speed to choose from."""
    speeds = np.linspace(idle_rad_s, max_rad_s * (1.0 - 1e-9), LINE_SPEEDS)
    most_nm = np.interp(speeds, curve_speed, full_load_nm)
    powers = np.linspace(0.0, float(np.max(most_nm * speeds)), LINE_POWERS)
    speed_grid, torque_grid = grid(fuel_speed), grid(fuel_torque)
    best = np.empty_like(powers)
    for k, power in enumerate(powers):
        torque = power / speeds
        reachable = torque <= most_nm * (1.0 + 1e-9)
        rates = [engine.fuel_rate(w, t, speed_grid, torque_grid, fuel_g_s, (0, 0))[0]
                 for w, t in zip(speeds[reachable], torque[reachable], strict=True)]
        best[k] = speeds[reachable][int(np.argmin(rates))]
    return powers, np.maximum.accumulate(best)


def torque_curve(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(grid, torque N·m) of a machine's torque limit against |speed| (ADVISOR's generator file
    tabulates both directions; the rows at speeds ≥ 0 are kept)."""
    speed, most = tables.curve(path, "speed_rad_s", ("max_torque_Nm",))
    tables.require(path, "max_torque_Nm", most, "values ≥ 0", most >= 0.0)
    keep = speed >= 0.0
    if keep.sum() < 2:
        raise InputError(path, "speed_rad_s", "at least two speeds ≥ 0")
    return grid(speed[keep]), most[keep]


def efficiency_map(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(speed grid, torque grid, efficiency [speed, torque]) of a machine's map."""
    speed, torque, efficiency = tables.grid_map(path, "speed_rad_s", "torque_Nm", "efficiency")
    tables.plausible_machine_map(path, efficiency)
    return grid(speed), grid(torque), efficiency
