"""What a top speed is (``hevsim.performance.top_speed``), on made-up full-throttle runs: the
speed the car holds at the run's end, never a peak it cannot hold; a speed not yet held is a
bound, and says which."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import hevsim
from hevsim import performance as perf
from hevsim.units import MPS_PER_KMH

TIME_S = np.arange(0.0, perf.TOP_SPEED_RUN_S + perf.REST_S + 1.0)


def run_of(speed_kmh: np.ndarray, soc: np.ndarray, limit: np.ndarray) -> pd.DataFrame:
    return pd.DataFrame({"time_s": TIME_S, "speed_mps": speed_kmh * MPS_PER_KMH, "soc": soc,
                         "limit": pd.Categorical(limit)})


def top_speed(monkeypatch, vehicle: str, run: pd.DataFrame) -> tuple[float, str, str]:
    """(km/h, status, limit) of ``vehicle`` on ``run``, given as its full-throttle trace."""
    monkeypatch.setattr(perf, "full_throttle", lambda *args: run)
    speed_mps, status, limit = perf.top_speed(hevsim.load_vehicle(vehicle), 1.0)
    return speed_mps / MPS_PER_KMH, status, limit


def test_a_peak_on_the_batterys_charge_is_not_the_top_speed(monkeypatch) -> None:
    """As insight2000 runs: 198 km/h at 140 s while its battery drains, then 186.2 km/h held
    with the battery at its floor. The peak had been reported."""
    speed = np.interp(TIME_S, [0.0, 140.0, 300.0, TIME_S[-1]], [0.0, 198.0, 186.2, 186.2])
    soc = np.interp(TIME_S, [0.0, 200.0, TIME_S[-1]], [0.6, 0.2, 0.2])
    run = run_of(speed, soc, np.full(TIME_S.size, "engine_torque"))
    assert top_speed(monkeypatch, "insight2000", run) == (pytest.approx(186.2), "sustained", "engine_torque")


def test_a_car_still_slowing_at_the_end_gives_an_upper_bound(monkeypatch) -> None:
    """Slowing by 0.005 m/s² had passed as settled: its mean acceleration is below 0.01."""
    speed = 180.0 - 0.005 * TIME_S / MPS_PER_KMH
    run = run_of(speed, np.full(TIME_S.size, 0.2), np.full(TIME_S.size, "engine_torque"))
    assert top_speed(monkeypatch, "insight2000", run)[1] == "still_slowing"
    assert perf.TOP_SPEED_STATUS["still_slowing"].endswith("an upper bound")


def test_a_car_still_accelerating_at_the_end_gives_a_lower_bound(monkeypatch) -> None:
    speed = 100.0 + 0.01 * TIME_S / MPS_PER_KMH
    run = run_of(speed, np.full(TIME_S.size, 0.2), np.full(TIME_S.size, "engine_torque"))
    assert top_speed(monkeypatch, "insight2000", run)[1] == "still_accelerating"
    assert perf.TOP_SPEED_STATUS["still_accelerating"].endswith("a lower bound")


def test_a_hybrid_whose_battery_still_runs_down_gives_an_upper_bound(monkeypatch) -> None:
    """A steady speed on a draining battery: the engine alone will hold less once it is empty."""
    run = run_of(np.full(TIME_S.size, 160.0), np.linspace(0.9, 0.3, TIME_S.size), np.full(TIME_S.size, "battery_power"))
    assert top_speed(monkeypatch, "advisor_small_series", run) == (pytest.approx(160.0), "battery_running_down",
                                                                   "battery_power")


def test_an_electric_car_holds_its_top_speed_until_its_battery_runs_out(monkeypatch) -> None:
    """As leaf2016 runs: 185.8 km/h until its battery reaches its floor at 1,100 s, then slowing
    to a stop. Its battery, its only source, always runs down: the speed before it is empty counts."""
    speed = np.interp(TIME_S, [0.0, 200.0, 1100.0, 1150.0], [0.0, 185.8, 185.8, 0.0])
    soc = np.interp(TIME_S, [0.0, 1100.0], [0.95, 0.05])
    limit = np.where(TIME_S >= 1100.0, "soc_low", "battery_power")
    assert top_speed(monkeypatch, "leaf2016", run_of(speed, soc, limit)) == (pytest.approx(185.8), "sustained",
                                                                             "battery_power")


def test_an_electric_car_whose_battery_runs_out_on_the_way_up_gives_its_peak_as_such(monkeypatch) -> None:
    """A 0.5 kWh Leaf empties at 134.5 km/h, still accelerating: that is its peak, not a lower bound
    of a speed it could reach."""
    speed = np.interp(TIME_S, [0.0, 60.0, 120.0], [0.0, 134.5, 0.0])
    limit = np.where(TIME_S >= 60.0, "soc_low", "battery_power")
    run = run_of(speed, np.interp(TIME_S, [0.0, 60.0], [0.95, 0.05]), limit)
    last_before_empty = speed[TIME_S < 60.0][-1]
    assert top_speed(monkeypatch, "leaf2016", run) == (pytest.approx(last_before_empty), "battery_ran_out",
                                                       "battery_power")
    assert perf.TOP_SPEED_STATUS["battery_ran_out"].endswith("not a speed held")


def test_an_electric_car_that_starts_empty_has_no_top_speed(monkeypatch) -> None:
    """From its SOC floor the car never moves: no figure (NaN), not 0 km/h sustained."""
    run = run_of(np.zeros(TIME_S.size), np.full(TIME_S.size, 0.05), np.full(TIME_S.size, "soc_low"))
    speed, status, _ = top_speed(monkeypatch, "leaf2016", run)
    assert speed != speed and status == "battery_ran_out"


def test_a_speed_not_reached_in_the_sprint_is_not_read_as_never_reached() -> None:
    """A 4,000 kg Geo holds 131.9 km/h but takes over a minute to 60 mph: its table had read "0-60 mph  not
    reached" beside that top speed."""
    figures = perf.Performance("advisor_small_conventional", 0.025, np.nan, np.nan, np.nan, 131.87, "sustained",
                               "engine_torque", 1.79, False, {"engine_torque": 1.0})
    rows = dict(line.split("  ", 1) for line in perf.performance_table(figures).splitlines())
    assert rows["0-60 mph"].strip() == rows["50-70 mph"].strip() == f"not reached in {perf.SPRINT_S:g} s"
