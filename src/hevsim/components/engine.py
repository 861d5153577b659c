"""Spark-ignition engine: torque from the throttle between its closed-throttle and full-load
curves, fuel rate from the measured map.

Speeds in rad/s, torques in N·m at the crankshaft, fuel rates in g/s.
"""

from __future__ import annotations

import numpy as np

from ..jit import compiled
from .interpolation import KNOTS, bilerp, cell_near, fraction, lerp


@compiled
def torque_curves(speed_rad_s: float, speed_grid: np.ndarray, max_torque_nm: np.ndarray, closed_throttle_nm: np.ndarray,
                  max_speed_rad_s: float, near: int) -> tuple[float, float, int]:
    """(wide-open-throttle torque T_max(ω), closed-throttle torque T_ct(ω)) in N·m, both on one
    speed grid, and the grid cell read; T_max is zero at and above the governed speed."""
    i, t = cell_near(speed_grid, speed_rad_s, near)
    full_load = lerp(max_torque_nm, i, t) if speed_rad_s < max_speed_rad_s else 0.0
    return full_load, lerp(closed_throttle_nm, i, t), i


@compiled
def throttle_torque(throttle: float, closed_throttle_nm: float, full_load_nm: float) -> float:
    """T_e = T_ct + PT·(T_max − T_ct), N·m, with T_ct ≤ 0 the closed-throttle (motoring) torque.

    Replaces the thesis's eq. 4, T_e = PT·(T_max + T_ct), which adds a drag torque to a drive
    torque and gives zero, not engine braking, at closed throttle (SPEC.md §2.3).
    """
    return closed_throttle_nm + throttle * (full_load_nm - closed_throttle_nm)


@compiled
def fuel_rate(speed_rad_s: float, torque_nm: float, speed_grid: np.ndarray, torque_grid: np.ndarray,
              fuel_g_s: np.ndarray, near: tuple[int, int]) -> tuple[float, tuple[int, int]]:
    """Fuel rate ṁ_f(ω, T) of a fired engine, g/s: bilinear on the measured map; and the cell read.

    Below the map's lowest torque (7.6 N·m for the Insight) the rate is extended linearly
    along the lowest two torque columns, the Willans-line behaviour of SI engines (fuel rate
    affine in brake torque at fixed speed), down to idle at zero brake torque; it never goes
    negative. Above the grid it is clamped. Speed is clamped to the map.
    """
    i, ts = cell_near(speed_grid, speed_rad_s, near[0])
    if torque_nm >= torque_grid[KNOTS, 0]:
        j, tt = cell_near(torque_grid, torque_nm, near[1])
    else:
        j = 0
        tt = fraction(torque_grid, np.uint64(0), torque_nm)  # negative: below the first cell
    return max(bilerp(fuel_g_s, i, ts, j, tt), 0.0), (i, j)
