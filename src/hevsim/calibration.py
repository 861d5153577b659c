"""Calibrating road load on one EPA test, to predict the other.

Only a parameter a real car has is calibrated: the tyres' rolling-resistance coefficient, which
for the Insight is an estimate (ADVISOR WH_INSIGHT: the small-car 0.009 less 40 % for Honda's
low-rolling-resistance claim, 0.0054). It is solved for on the SOC-corrected highway test,
whose fuel is dominated by road load; the city test is then a prediction.
"""

from __future__ import annotations

from dataclasses import dataclass

from scipy.optimize import brentq

from .procedures import hwfet_epa, parameter, with_parameter
from .vehicles import Vehicle

EPA_HWFET_RAW_MPG = 89.7   # SPEC.md §4: 70 mpg label / 0.78 (2000 Insight, 5-speed)
EPA_FTP_RAW_MPG = 67.8     # SPEC.md §4: 61 mpg label / 0.90
ROLLING_RESISTANCE_BRACKET = (0.003, 0.015)  # every passenger-car tyre lies inside


@dataclass(frozen=True)
class Calibration:
    parameter: str
    value: float
    target: str
    target_mpg: float


def with_rolling_resistance(vehicle: Vehicle, coefficient: float) -> Vehicle:
    return with_parameter(vehicle, "rolling_resistance_coefficient", coefficient)


def calibrate_rolling_resistance(vehicle: Vehicle, target_mpg: float = EPA_HWFET_RAW_MPG,
                                 dt: float | None = None) -> Calibration:
    """The rolling-resistance coefficient at which the SOC-corrected EPA highway test gives
    ``target_mpg`` (Brent's method, to 1e-6)."""

    def miss(coefficient: float) -> float:
        test = hwfet_epa(with_rolling_resistance(vehicle, coefficient), dt, trace=False)
        return test.mpg_us_soc_corrected - target_mpg

    value = brentq(miss, *ROLLING_RESISTANCE_BRACKET, xtol=1e-6)
    return Calibration(*in_file_terms(vehicle, float(value)), "hwfet_epa", target_mpg)


def in_file_terms(vehicle: Vehicle, coefficient: float) -> tuple[str, float]:
    """A rolling-resistance coefficient f_r as the key by which the vehicle file gives its road
    load, and its value there: f_r itself, or a coast-down's a = f_r·M·g in the file's unit of force."""
    coast_down = vehicle.spec.chassis.coast_down
    if coast_down is None:
        return "chassis.rolling_resistance_coefficient", coefficient
    weight_n = parameter(vehicle, "mass_kg") * parameter(vehicle, "gravity_m_s2")
    return f"chassis.coast_down.{coast_down.KEYS[0]}", coefficient * weight_n / coast_down.FORCE_UNIT_N

ROLLING_RESISTANCE_ESTIMATE = 0.0054  # ADVISOR WH_INSIGHT, the value before calibration
