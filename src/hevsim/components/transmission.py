"""Manual gearbox with final drive and a launch clutch.

Ratios are overall (gear × final drive), engine side to wheel side. Gearbox losses are a torque
at the wheel side, looked up on (output speed, output torque), that always opposes motion:
spin and mesh losses resist rotation whichever way power flows.
"""

from __future__ import annotations

import numpy as np

from ..jit import compiled
from ..units import MPS_PER_KMH
from .interpolation import interp2_page


# Without downshift speeds in the vehicle file, a gear is shifted down this far below the speed it
# was shifted up at (hevsim choice, 5 km/h): wide enough that a car holding a speed near a shift
# point keeps its gear, narrow enough to keep the engine near the speeds the recommended upshift
# points leave it at.
DOWNSHIFT_HYSTERESIS_MPS = 5.0 * MPS_PER_KMH


@compiled
def default_downshift_speed(upshift_speed_mps: float, ratio_above: float, launch_speed_rad_s: float,
                            wheel_radius_m: float) -> float:
    """The speed, m/s, below which a gear of overall ratio ``ratio_above`` is shifted down to the
    one below it (hevsim choice): its upshift speed less ``DOWNSHIFT_HYSTERESIS_MPS``, but not
    below where its engine would fall to its launch speed (the slowest it drives the car at
    without slipping the clutch), and never above the upshift speed. Worked out as the car
    drives, from its parameters: a batch's final drive, wheel or launch speed moves it."""
    lugging = launch_speed_rad_s * wheel_radius_m / ratio_above
    return min(upshift_speed_mps, max(upshift_speed_mps - DOWNSHIFT_HYSTERESIS_MPS, lugging))


@compiled
def gear_for_speed(speed_mps: float, upshift_speeds_mps: np.ndarray) -> int:
    """Gear (0-based index) by vehicle speed: gear k+1 once v ≥ upshift_speeds[k] (ADVISOR
    PTC_INSIGHT's speed schedule: 24, 40, 64 and 75 km/h): the gear a driver picks for the speed
    with the clutch out; engaged, the gear shifts down at lower speeds (``crank.schedule_gear``).
    """
    gear = 0
    for k in range(upshift_speeds_mps.shape[0]):
        if speed_mps >= upshift_speeds_mps[k]:
            gear = k + 1
    return gear


@compiled
def loss_torque(gear: int, output_speed_rad_s: float, output_torque_nm: float, speed_grid: np.ndarray,
                torque_grid: np.ndarray, loss_nm: np.ndarray, near: tuple[int, int]) -> tuple[float, tuple[int, int]]:
    """Gearbox loss torque at the wheel side, N·m (≥ 0), for this gear and operating point, and the cell read."""
    loss, cell = interp2_page(speed_grid, torque_grid, loss_nm, gear, output_speed_rad_s, output_torque_nm, near)
    return max(loss, 0.0), cell


@compiled
def wheel_torque(input_torque_nm: float, overall_ratio: float, loss_nm: float,
                 wheel_speed_rad_s: float) -> float:
    """Torque at the wheels, N·m: T_w = N·T_in − T_loss while rolling (eq. 15 with losses).

    At standstill the loss is a static friction: it can hold the car but not push it back.
    """
    ideal = overall_ratio * input_torque_nm
    if wheel_speed_rad_s > 0.0:
        return ideal - loss_nm
    return max(ideal - loss_nm, 0.0) if ideal > 0.0 else 0.0


@compiled
def input_torque(output_torque_nm: float, overall_ratio: float, loss_nm: float) -> float:
    """Torque at the gearbox input, N·m, that gives ``output_torque_nm`` at the wheels:
    T_in = (T_w + T_loss)/N, with T_loss (≥ 0) read at the output speed and torque the map is
    tabulated on (the inverse of ``wheel_torque``). Power in minus power out is T_loss·ω_w."""
    return (output_torque_nm + loss_nm) / overall_ratio


@compiled
def lumped_input_power(output_power_w: float, efficiency: float) -> float:
    """Input power, W, of a drivetrain with one constant efficiency η each way: P/η driving,
    P·η braking back through it (NREL FASTSim's ``trans_eff``). The loss is never negative."""
    if output_power_w > 0.0:
        return output_power_w / efficiency
    return output_power_w * efficiency


@compiled
def clutch_slip_loss_w(torque_nm: float, engine_speed_rad_s: float, input_speed_rad_s: float) -> float:
    """Heat in a slipping dry clutch, W: transmitted torque × slip speed, T·(ω_e − ω_in).

    A dry clutch carries torque only from its faster side to its slower one, so the loss is
    never negative; the powertrain slips it only to drive the wheels (T ≥ 0, ω_e ≥ ω_in)."""
    return torque_nm * (engine_speed_rad_s - input_speed_rad_s)
