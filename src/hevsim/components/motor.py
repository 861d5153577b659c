"""Motor/generator on the crankshaft (Honda IMA): torque limits and electrical power.

Sign convention: positive torque drives the shaft (motoring, battery discharges); negative
torque loads it (generating, battery charges). Speeds rad/s, torques N·m, powers W.
"""

from __future__ import annotations

import numpy as np

from ..jit import compiled, inlined
from .interpolation import interp1, interp2


@compiled
def torque_limit(speed_rad_s: float, speed_grid: np.ndarray, max_torque_nm: np.ndarray, near: int) -> tuple[float, int]:
    """Largest torque magnitude the machine can give at this speed, N·m (same both ways), and the cell read."""
    return interp1(speed_grid, max_torque_nm, abs(speed_rad_s), near)


@compiled
def efficiency(speed_rad_s: float, torque_nm: float, speed_grid: np.ndarray, torque_grid: np.ndarray,
               efficiency_map: np.ndarray, near: tuple[int, int]) -> tuple[float, tuple[int, int]]:
    """Motor-plus-inverter efficiency η(ω, T), 0..1, bilinear on the map, and the cell read."""
    return interp2(speed_grid, torque_grid, efficiency_map, abs(speed_rad_s), torque_nm, near)


@compiled
def efficiency_at_full_torque(speed_rad_s: float, limit_speed_grid: np.ndarray, max_torque_nm: np.ndarray,
                              speed_grid: np.ndarray, torque_grid: np.ndarray, efficiency_map: np.ndarray,
                              cells: np.ndarray, at: int) -> float:
    """η at the machine's largest torque at this speed (a starter cranking an engine), read from
    cells of its own, ``cells[at]`` (the torque curve's) and the two after it (the map's): a
    look-up at a speed of its own leaves a running point's cells alone, and one at the same speed
    every step finds its cells at once, where fresh ones had bisected each grid every time."""
    most, cells[at] = torque_limit(speed_rad_s, limit_speed_grid, max_torque_nm, cells[at])
    eta, (cells[at + 1], cells[at + 2]) = efficiency(speed_rad_s, most, speed_grid, torque_grid, efficiency_map,
                                                     (cells[at + 1], cells[at + 2]))
    return eta


@compiled
def electrical_power(torque_nm: float, speed_rad_s: float, efficiency_: float) -> float:
    """Electrical power at the machine's terminals, W (positive = drawn from the battery).

    Motoring P = T·ω/η; generating P = T·ω·η. The thesis's eq. 12, P = η·T·ω, is right only
    for the generator: a motor draws more than its shaft power, not less (docs/departures.md).
    """
    mechanical_w = torque_nm * speed_rad_s
    if mechanical_w > 0.0:
        return mechanical_w / efficiency_
    return mechanical_w * efficiency_


@compiled
def torque_for_electrical_power(power_w: float, speed_rad_s: float, efficiency_: float) -> float:
    """Shaft torque, N·m, that draws (power_w > 0) or delivers (power_w < 0) this electrical power."""
    if speed_rad_s <= 0.0:
        return 0.0
    if power_w > 0.0:
        return power_w * efficiency_ / speed_rad_s
    return power_w / (efficiency_ * speed_rad_s)


@compiled
def power_curve_efficiency(mechanical_w: float, max_power_w: float, fraction_grid: np.ndarray,
                           efficiency_curve: np.ndarray, near: int) -> tuple[float, int]:
    """Efficiency of a machine described by its efficiency against |shaft power| / P_max alone
    (NREL FASTSim's ``mc_eff_map`` over ``mc_pwr_out_perc``), the same both ways; and the cell
    read. Linear between the curve's points, clamped at its ends."""
    return interp1(fraction_grid, efficiency_curve, abs(mechanical_w) / max_power_w, near)


@compiled
def power_curve_limit_w(max_power_w: float, max_torque_nm: float, speed_rad_s: float) -> tuple[float, bool]:
    """The most shaft power, W, of a power-curve machine at this speed: P_max, or below its base
    speed T_max·ω where it has a torque limit (inf: none, as in FASTSim's records); and whether
    the torque binds there."""
    by_torque = max_torque_nm * speed_rad_s
    return (by_torque, True) if by_torque < max_power_w else (max_power_w, False)


@inlined
def mechanical_power_for_electrical(electrical_w: float, max_power_w: float, fraction_grid: np.ndarray,
                                    efficiency_curve: np.ndarray) -> float:
    """Shaft power, W, of a power-curve machine that draws (> 0) or delivers (< 0) this
    electrical power: the root of P_e(P_m) = P_elec, which is strictly increasing in P_m,
    by bisection (the curve is piecewise linear, so there is no closed form worth the cases)."""
    low, high = min(electrical_w, 0.0) * 2.0, max(electrical_w, 0.0)
    for _ in range(60):
        middle = 0.5 * (low + high)
        eta = interp1(fraction_grid, efficiency_curve, abs(middle) / max_power_w, 0)[0]
        if electrical_power(middle, 1.0, eta) < electrical_w:
            low = middle
        else:
            high = middle
    return low
