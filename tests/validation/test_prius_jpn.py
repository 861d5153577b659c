"""prius_jpn (the 1998-2000 Japanese Prius, ADVISOR's PRIUS_JPN) against what was published of
the real car. Nothing of prius_jpn is fitted to these figures.

- Fuel economy: Toyota's figure for the car on the Japanese 10-15 mode, 66 mpg (28 km/L), as
  quoted by Santini, Anderson et al. (Argonne National Laboratory), "Gasoline-Fueled Hybrid vs.
  Conventional Vehicle Emissions and Fuel Economy". Compared charge-sustaining (SOC-corrected,
  SAE J1711-style), within 10 %.
- Behaviour, against ANL's dynamometer tests of the car as ADVISOR's PTC_PRIUS_JPN records them:
  "from recent files looks like 28 mph (45 kph) is max speed with which engine can be off"; the
  highest engine speed in the ANL test data 3500 rpm; no idling (``idling_allowed`` = 0); MG1
  within its 5500 rpm; and the car launches electrically. Run on the measured speed trace of
  ANL's test 6 on the 10-15 mode (ADVISOR CYC_1015_6PRIUS, data/prius_jpn_japan_10_15_anl_test6.csv).
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

import hevsim
from hevsim import procedures

TOYOTA_10_15_MPG = 66.0
ANL_TEST_6 = Path(__file__).parent / "data" / "prius_jpn_japan_10_15_anl_test6.csv"
KMH_PER_MPS = 3.6


@functools.cache
def measured_trace_run() -> hevsim.Result:
    return hevsim.simulate("prius_jpn", str(ANL_TEST_6))


@pytest.mark.xfail(strict=True, reason="58.3 mpg SOC-corrected, -11.7 % of Toyota's 66: ADVISOR's axle drag "
                                       "(WH_PRIUS_JPN, 21 N) on its generic rolling resistance 0.009 (its file: "
                                       "'NEEDS rrc yet'); 61.0 mpg, -7.5 %, without the drag")
def test_japan_10_15_fuel_economy_within_10_percent_of_toyotas() -> None:
    """SOC-corrected, against Toyota's 66 mpg, a manufacturer's figure of the car on the 10-15 mode."""
    test = procedures.single_cycle("prius_jpn", "japan_10_15", trace=False)
    mpg = test.mpg_us_soc_corrected
    assert test.correction.method == "charge_balanced"
    assert abs(mpg / TOYOTA_10_15_MPG - 1.0) <= 0.10, f"{mpg:.2f} mpg against {TOYOTA_10_15_MPG} mpg"


def test_measured_trace_is_followed() -> None:
    assert measured_trace_run().summary.trace_followed


def test_every_launch_is_electric() -> None:
    """At the first step of every move off from rest the engine is stopped (the battery, above
    the SOC below which the engine must run, drives the car away)."""
    trace = measured_trace_run().trace
    moving = trace.speed_mps.to_numpy() > 0.0
    launches = np.flatnonzero(moving[1:] & ~moving[:-1]) + 1
    # the 10-15 mode's seven, as the shipped cycle has; the log's 1 mm/s at some stops, read as rest
    # (csv_reader.STANDSTILL_MPS), had counted as seven more
    assert launches.size == 7
    assert (trace.soc.to_numpy()[launches] > hevsim.load_vehicle("prius_jpn").spec.control.engine_must_run_below_soc).all()
    assert (trace.engine_speed_rad_s.to_numpy()[launches] == 0.0).all()


def test_no_idling_at_a_stop() -> None:
    """Standing still the engine is off (PTC_PRIUS_JPN ``idling_allowed`` = 0) while the SOC is above
    the level below which the engine must run."""
    trace = measured_trace_run().trace
    standing = (trace.speed_mps.to_numpy() == 0.0) & (trace.soc.to_numpy() >= 0.5)
    assert standing.any() and (trace.engine_speed_rad_s.to_numpy()[standing] == 0.0).all()


def test_engine_speed_within_anls_measured_range() -> None:
    """No higher than the 3500 rpm ANL measured on its tests (a prediction: the line is the fuel map's)."""
    assert measured_trace_run().trace.engine_speed_rad_s.max() * 30.0 / np.pi <= 3500.0


def test_mg1_within_its_speed_range() -> None:
    """MG1 turns both ways, within PTC_PRIUS_JPN's 5500 rpm, on the measured trace (a prediction:
    the sun's speed follows from the engine's line and the ring's by the Willis equation); the
    engine's stops while the car moves spin it backwards."""
    rpm = measured_trace_run().trace.generator_speed_rad_s.to_numpy() * 30.0 / np.pi
    assert rpm.min() < 0.0 < rpm.max()
    assert np.abs(rpm).max() <= 5500.0


def test_engine_drives_above_45_kmh() -> None:
    """Driving (the wheels asking for torque) above 45 km/h the engine always runs."""
    trace = measured_trace_run().trace
    driving_fast = (trace.wheel_torque_asked_nm.to_numpy() > 0.0) & (trace.speed_mps.to_numpy() * KMH_PER_MPS > 45.0)
    assert driving_fast.any() and (trace.engine_speed_rad_s.to_numpy()[driving_fast] > 0.0).all()


def test_engine_never_off_above_45_kmh() -> None:
    """Braking too, the engine stops only below 45 km/h. A row holds a step of the default 1 s,
    cut where the speed crosses 45 km/h; its engine speed is its longest piece's. So no step
    with the engine off starts and ends above 45 km/h."""
    trace = measured_trace_run().trace
    start = trace.speed_mps.to_numpy()
    end = np.append(start[1:], start[-1])
    off = trace.engine_speed_rad_s.to_numpy() == 0.0
    assert off.any() and (np.minimum(start, end)[off] * KMH_PER_MPS).max() <= 45.0 + 1e-9
