"""A logged speed's noise: the fluctuation measure that warns of it, and the smoothing that removes it."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import hevsim
from hevsim.cycles import DriveCycle, FluctuatingCycleWarning, list_cycles, load_cycle
from hevsim.cycles.drive_cycle import FLUCTUATION_WARNING, FLUCTUATION_WARNING_MPS2
from hevsim.errors import InputError
from tests.helpers import in_process

VEHICLE = "insight2000"


def noisy_udds(sigma_mps: float, seed: int = 1) -> DriveCycle:
    """UDDS sampled at 10 Hz with white noise of ``sigma_mps`` on its speed, as a GPS log has."""
    udds = load_cycle("udds")
    time = np.arange(0.0, udds.time_s[-1], 0.1)
    speed = np.interp(time, udds.time_s, udds.speed_mps) + np.random.default_rng(seed).normal(0.0, sigma_mps, time.size)
    return DriveCycle(f"udds_noise_{sigma_mps:g}", time, np.clip(speed, 0.0, None))


# --- the measure ---------------------------------------------------------------------------------

@pytest.mark.parametrize("name", list_cycles())
@pytest.mark.parametrize("step", [0.1, 0.5])
def test_no_shipped_cycle_is_taken_for_noise(name: str, step: float) -> None:
    """Sampled finer than a second (their own samples are 1 s apart or more): at most 0.067 (US06)."""
    assert load_cycle(name).resample(step).fluctuation < FLUCTUATION_WARNING


def test_noise_of_two_centimetres_a_second_at_10_hz_is() -> None:
    assert noisy_udds(0.02).fluctuation > FLUCTUATION_WARNING


def test_a_steady_speed_or_a_coarse_or_short_cycle_has_none() -> None:
    """No changes within a second to tell apart: 0, not the ratio of rounding errors."""
    assert DriveCycle("steady", np.arange(0.0, 100.0, 0.1), np.full(1000, 20.0)).fluctuation == 0.0
    assert load_cycle("japan_10_15").fluctuation == 0.0  # given at its breakpoints, seconds apart
    assert DriveCycle("short", np.array([0.0, 0.3, 0.6]), np.array([0.0, 1.0, 0.0])).fluctuation == 0.0
    assert load_cycle("udds").fluctuation == 0.0  # sampled at 1 s


def test_the_check_adds_no_samples_to_a_long_cycle(monkeypatch) -> None:
    """Judged at the cycle's own samples: a cycle within the step limit is not refused for it,
    nor for a gap of a year in a 10 Hz log."""
    monkeypatch.setenv("HEVSIM_MAX_STEPS", "20000")
    time = np.r_[np.arange(0.0, 1000.0, 0.1), 3.2e7 + np.arange(0.0, 900.0, 0.1)]
    log = DriveCycle("gap", time, np.full(time.size, 10.0) + np.random.default_rng(4).normal(0.0, 0.1, time.size))
    assert log.fluctuation > FLUCTUATION_WARNING


def test_a_gap_past_any_integer_is_refused_in_one_line() -> None:
    cycle = DriveCycle("huge_gap", np.array([0.0, 10.0, 1e18, 2e18]), np.zeros(4))
    with pytest.raises(InputError, match="huge_gap: time_s"):
        cycle.smoothed(0.01)


def test_positive_kinetic_energy_of_one_acceleration() -> None:
    """0 → 10 m/s over 10 s, held 10 s: PKE = v²/x = 100 / (50 + 100) m/s²."""
    cycle = DriveCycle("launch", np.array([0.0, 10.0, 20.0]), np.array([0.0, 10.0, 10.0]))
    assert cycle.positive_kinetic_energy_mps2 == pytest.approx(100.0 / 150.0, rel=1e-12)
    assert DriveCycle("parked", np.array([0.0, 5.0]), np.zeros(2)).fluctuation == 0.0


# --- smoothing -----------------------------------------------------------------------------------

def test_a_steady_speed_and_a_steady_acceleration_are_left_as_they_are() -> None:
    time = np.arange(0.0, 20.0, 0.1)
    for speed in (np.full(time.size, 7.0), 0.5 * time):
        np.testing.assert_allclose(DriveCycle("steady", time, speed).smoothed(1.0).speed_mps, speed, rtol=0,
                                   atol=1e-12)


def test_smoothing_keeps_the_stops_the_ends_and_the_distance() -> None:
    cycle = noisy_udds(0.15)
    smooth = cycle.smoothed(1.0)
    assert np.array_equal(smooth.time_s, cycle.time_s)
    assert smooth.speed_mps[0] == cycle.speed_mps[0] and smooth.speed_mps[-1] == cycle.speed_mps[-1]
    assert (smooth.speed_mps >= 0.0).all()
    assert smooth.distance_m == pytest.approx(cycle.distance_m, rel=1e-4)
    stop = DriveCycle("stop", np.arange(0.0, 30.0), np.r_[np.full(10, 5.0), np.zeros(10), np.full(10, 5.0)])
    stop = stop.smoothed(2.0)  # at rest from 10 to 19 s: a window of 2 s sees only rest from 11 to 18 s
    assert (stop.speed_mps[(stop.time_s >= 11.0) & (stop.time_s <= 18.0)] == 0.0).all()
    assert smooth.name == "udds_noise_0.15 smoothed over 1 s"


def test_a_cycle_given_at_its_breakpoints_keeps_its_stops_and_cruises() -> None:
    """Samples tens of seconds apart: the stops and the cruise keep their speed but within half a
    window of their ends (a breakpoint's mean spread over the whole piece had made them crawls)."""
    cycle = DriveCycle("breakpoints", np.array([0.0, 10.0, 20.0, 60.0, 70.0, 100.0]),
                       np.array([0.0, 0.0, 15.0, 15.0, 0.0, 0.0]))
    smooth = cycle.smoothed(1.0)
    time, speed = smooth.time_s, smooth.speed_mps
    assert (speed[(time < 9.5) | (time > 70.5)] == 0.0).all()
    np.testing.assert_allclose(speed[(time > 20.5) & (time < 59.5)], 15.0, rtol=0, atol=1e-9)
    assert smooth.distance_m == pytest.approx(cycle.distance_m, rel=1e-12)


def test_a_noisy_grade_is_smoothed_and_a_steady_one_kept() -> None:
    time = np.arange(0.0, 60.0, 0.1)
    ramp = 0.001 * time
    noisy = ramp + np.random.default_rng(2).normal(0.0, 0.02, time.size)
    cycle = DriveCycle("hill", time, np.full(time.size, 10.0), noisy).smoothed(1.0)
    assert np.std(cycle.grade - ramp) < 0.4 * np.std(noisy - ramp)  # a mean of ten: 1/√10 of the noise
    steady = DriveCycle("hill", time, np.full(time.size, 10.0), ramp).smoothed(1.0)
    np.testing.assert_allclose(steady.grade, ramp, rtol=0, atol=1e-12)


def test_the_smoothed_log_gives_the_same_fuel_at_any_step() -> None:
    """The log's noise at 10 Hz (0.15 m/s) quadruples the fuel at a 0.1 s step; smoothed over a
    second, a 0.1 s and a 1 s step agree within 2 % (1.0 % measured)."""
    noisy = noisy_udds(0.15)
    fuel = {dt: hevsim.simulate(VEHICLE, noisy.smoothed(1.0), dt, trace=False).summary.fuel_g for dt in (0.1, 1.0)}
    assert fuel[0.1] == pytest.approx(fuel[1.0], rel=0.02)
    with pytest.warns(FluctuatingCycleWarning):
        raw = hevsim.simulate(VEHICLE, noisy, 0.1, trace=False).summary.fuel_g
    assert raw > 2.0 * fuel[0.1]


def test_negligible_noise_on_a_cruise_is_no_warning() -> None:
    """A cruise's own PKE is next to none: 1 mm/s of noise at 10 Hz is 13 times it, but adds only
    0.01 m/s² (the warning asks for 0.05 too)."""
    time = np.arange(0.0, 600.0, 0.1)
    cruise = DriveCycle("cruise", time, 25.0 + np.random.default_rng(3).normal(0.0, 0.001, time.size))
    assert cruise.fluctuation > FLUCTUATION_WARNING
    assert cruise.positive_kinetic_energy_mps2 < FLUCTUATION_WARNING_MPS2
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hevsim.simulate(VEHICLE, cruise, trace=False)


def test_a_run_warns_once_per_fluctuating_cycle() -> None:
    noisy = noisy_udds(0.05)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(2):
            hevsim.simulate(VEHICLE, noisy, trace=False)
        hevsim.simulate(VEHICLE, load_cycle("nycc"), trace=False)
    assert [w.category for w in caught] == [FluctuatingCycleWarning]
    assert "udds_noise_0.05: speed:" in str(caught[0].message)


@pytest.mark.parametrize("window", [0.0, 1e-12, 0.009, -1.0, np.nan, np.inf, 137.0, "1", None])
def test_a_window_that_is_no_time_is_refused(window) -> None:
    """Over less than 0.01 s a mean of the running distance loses its digits (1e-12 s: UDDS lost 467 m)."""
    with pytest.raises(InputError, match="window_s"):
        load_cycle("udds").smoothed(window)


# --- the command line ----------------------------------------------------------------------------

def test_the_command_line_warns_in_one_line_and_smooths(tmp_path: Path, capsys) -> None:
    noisy = noisy_udds(0.05)
    log = tmp_path / "log.csv"
    log.write_text("time_s,speed_mps\n" + "".join(f"{t:.1f},{v:.4f}\n" for t, v in zip(noisy.time_s, noisy.speed_mps)))
    code, out, err = in_process(["run", "--vehicle", VEHICLE, "--cycle", str(log)], capsys)
    assert code == 0 and out
    assert err.startswith("hevsim: warning: ") and err.count("\n") == 1 and str(log) in err
    code, out, err = in_process(["run", "--vehicle", VEHICLE, "--cycle", str(log), "--smooth", "1"], capsys)
    assert code == 0 and "log smoothed over 1 s" in out and err == ""


def test_a_warning_made_an_error_is_one_line_and_exit_2(tmp_path: Path, capsys) -> None:
    noisy = noisy_udds(0.05)
    log = tmp_path / "log.csv"
    log.write_text("time_s,speed_mps\n" + "".join(f"{t:.1f},{v:.4f}\n" for t, v in zip(noisy.time_s, noisy.speed_mps)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code, out, err = in_process(["run", "--vehicle", VEHICLE, "--cycle", str(log)], capsys)
    assert code == 2 and out == "" and err.startswith("hevsim: error: ") and err.count("\n") == 1


@pytest.mark.parametrize("args, field", [(["--cycle", "udds", "--smooth", "0"], "--smooth: expected"),
                                         (["--cycle", "ftp75", "--smooth", "1"], "--smooth: expected")])
def test_a_bad_smoothing_is_one_line_and_exit_2(args: list[str], field: str, capsys) -> None:
    code, out, err = in_process(["run", "--vehicle", VEHICLE, *args], capsys)
    assert code == 2 and out == ""
    assert err.startswith("hevsim: error:") and field in err and err.count("\n") == 1
