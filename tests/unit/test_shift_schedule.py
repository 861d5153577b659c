"""The driver's shift schedule: up at the upshift speeds, down at the lower downshift speeds, no
hunting in between, kick-down when the gear cannot deliver, and the trace's reason for every
gear change."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import hevsim
from hevsim.components import transmission
from hevsim.powertrains import crank
from hevsim.units import MPS_PER_KMH
from tests.helpers import edit, spec, write_vehicle

CAR = "advisor_small_conventional"
UP_KMH = np.array([24.0, 40.0, 64.0, 75.0])
DOWN_KMH = np.array([18.0, 33.0, 55.0, 66.0])  # the file's, in the test's car below


DT = 0.1  # s: a step of the cycles below, and of their runs


def cycle(name: str, *legs: tuple[float, float]) -> hevsim.DriveCycle:
    """A cycle at 0.1 s from rest through (duration s, speed km/h reached at its end) legs,
    the speed linear within each."""
    times, speeds = [0.0], [0.0]
    for duration, kmh in legs:
        times.append(times[-1] + duration)
        speeds.append(kmh * MPS_PER_KMH)
    grid = np.arange(0.0, times[-1] + 1e-9, DT)
    return hevsim.DriveCycle(name, grid, np.interp(grid, times, speeds))


def changes(trace):
    """The rows whose gear is not the previous row's (the first row's is from neutral), with the
    previous row's gear as ``previous``."""
    gear = trace["gear"].to_numpy()
    previous = np.concatenate([[0], gear[:-1]])
    return trace.assign(previous=previous)[gear != previous]


@pytest.fixture(scope="module")
def car(tmp_path_factory) -> hevsim.Vehicle:
    raw = edit(spec(CAR), "transmission.downshift_speeds_kmh", DOWN_KMH.tolist())
    return hevsim.load_vehicle(write_vehicle(tmp_path_factory.mktemp("car"), raw))


def test_up_at_the_upshift_speeds_down_at_the_downshift_speeds(car):
    """0 → 90 km/h at 0.28 m/s², then slowly down to 5 km/h at 0.05 m/s², slower than the car
    coasts: the driver keeps a foot on the throttle all the way down."""
    trace = hevsim.simulate(car, cycle("through", (90.0, 90.0), (10.0, 90.0), (472.0, 5.0)), DT).trace
    moving = trace[trace["speed_mps"] > 0.0]
    assert (moving["wheel_torque_asked_nm"] > 0.0).all()
    shifts = changes(trace).iloc[1:]  # after the first gear from neutral
    up, down = shifts[shifts["gear"] > shifts["previous"]], shifts[shifts["gear"] < shifts["previous"]]
    assert up["gear"].tolist() == [2, 3, 4, 5] and down["gear"].tolist() == [4, 3, 2, 1]
    assert (up["shift_reason"] == "upshift_schedule").all() and (down["shift_reason"] == "downshift_schedule").all()
    # each row starts at the step's speed: the shift speed lies within the step's speed change
    step = 0.28 * DT + 1e-3
    np.testing.assert_allclose(up["speed_mps"], UP_KMH * MPS_PER_KMH, atol=step)
    np.testing.assert_allclose(down["speed_mps"], DOWN_KMH[::-1] * MPS_PER_KMH, atol=step)


@pytest.mark.parametrize(("legs", "gear"), [
    (((60.0, 66.0), (15.0, 61.5)), 4),   # up into 4th at 64 km/h, then held at 59 to 64 km/h
    (((60.0, 61.5),), 3),                # up to the same speeds from below: 3rd, up to 64 km/h
])
def test_no_hunting_between_the_down_and_upshift_speeds(car, legs, gear):
    """Within a gear's band (down 55, up 64 km/h, 3rd to 4th) the car keeps the gear it came in,
    for two minutes of ±1 km/h about 61.5 km/h."""
    base = cycle("band", *legs)
    time = np.concatenate([base.time_s, base.time_s[-1] + np.arange(0.1, 120.0, 0.1)])
    wobble = (61.5 + np.sin(2 * np.pi * (time[base.time_s.size:] - base.time_s[-1]) / 10.0)) * MPS_PER_KMH
    trace = hevsim.simulate(car, hevsim.DriveCycle("band", time, np.concatenate([base.speed_mps, wobble])), DT).trace
    held = trace.iloc[base.time_s.size:]
    assert (held["gear"] == gear).all()
    assert (held["shift_reason"] == "none").all()


def test_full_throttle_from_a_cruise_kicks_down(car):
    """Cruising at 80 km/h in 5th, the driver asks for 2 m/s², more than 5th can give: a
    kick-down, recorded as one."""
    trace = hevsim.simulate(car, cycle("kick", (100.0, 80.0), (30.0, 80.0), (5.0, 116.0)), DT).trace
    cruise = trace[(trace["time_s"] > 110.0) & (trace["time_s"] < 130.0)]
    assert (cruise["gear"] == 5).all()
    first = changes(trace[trace["time_s"] >= 130.0]).iloc[0]
    assert first["shift_reason"] == "kickdown" and first["gear"] < 5


@pytest.mark.parametrize("name", ["insight2000", CAR])
def test_every_gear_change_has_a_reason(name):
    """UDDS: a gear change is recorded with why it changed; a step without one with none."""
    trace = hevsim.simulate(name, "udds").trace
    changed = trace.index.isin(changes(trace).index)
    reason = trace["shift_reason"].astype(str).to_numpy()
    assert (reason[changed] != "none").all()
    assert (reason[~changed] == "none").all()
    assert {"upshift_schedule", "downshift_schedule", "declutched"} <= set(reason[changed])


def test_default_downshift_speeds():
    """Without downshift speeds in the file: 5 km/h below the upshift speeds, unless the engine
    in the higher gear would fall below its launch speed there."""
    up = UP_KMH * MPS_PER_KMH
    ratios = np.array([13.45, 7.57, 5.01, 3.77, 2.84])

    def defaults(launch_speed_rad_s: float) -> np.ndarray:
        return np.array([transmission.default_downshift_speed(speed, ratio, launch_speed_rad_s, 0.282)
                         for speed, ratio in zip(up, ratios[1:], strict=True)])

    plain = defaults(125.66)
    np.testing.assert_allclose(plain / MPS_PER_KMH, UP_KMH - 5.0)
    np.testing.assert_allclose(defaults(300.0), np.minimum(up, 300.0 * 0.282 / ratios[1:]))
    car = hevsim.load_vehicle(CAR)
    assert [crank.downshift_speed_mps(car.parameters, car.maps, k) for k in range(up.size)] == \
        pytest.approx(plain, abs=2e-3)


@pytest.mark.parametrize(("speeds", "message"), [
    ([18.0, 33.0, 55.0], "one speed per gear change"),
    ([18.0, 41.0, 55.0, 66.0], "not to exceed the upshift speeds"),
    ([18.0, 33.0, 30.0, 66.0], "to increase"),
])
def test_inconsistent_downshift_speeds(tmp_path: Path, speeds, message):
    path = write_vehicle(tmp_path, edit(spec(CAR), "transmission.downshift_speeds_kmh", speeds))
    with pytest.raises(hevsim.InputError, match=message):
        hevsim.load_vehicle(path)


UPWARD, DOWNWARD = {"upshift_schedule", "full_load_upshift"}, {"downshift_schedule", "kickdown"}


@pytest.mark.parametrize("name", ["insight2000", CAR])
def test_a_shift_reason_goes_the_way_the_gear_went(name):
    """At full throttle from rest, and on US06: an upshift's reason says up, a downshift's down.
    Kicked down at full throttle, the car shifts up again below the schedule's gear once the
    lower gear runs out of revs: a full-load upshift (it had read "kickdown")."""
    launch = hevsim.simulate(name, cycle("flat_out", (1.0, 0.0), (1.0, 200.0), (40.0, 200.0)), DT).trace
    for trace in (launch, hevsim.simulate(name, "us06", DT).trace):
        moved = changes(trace)
        moved = moved[moved["previous"] > 0]  # from a gear, not from neutral
        reason = moved["shift_reason"].astype(str)
        assert (moved["gear"][reason.isin(UPWARD)] > moved["previous"][reason.isin(UPWARD)]).all()
        assert (moved["gear"][reason.isin(DOWNWARD)] < moved["previous"][reason.isin(DOWNWARD)]).all()
    assert "full_load_upshift" in set(changes(launch)["shift_reason"].astype(str))


@pytest.mark.parametrize(("engaged", "held_s", "expected"), [(2.0, 0.4, 0.6), (2.0, 0.99, 0.01), (0.0, 0.4, None),
                                                            (2.0, 1.0, None), (2.0, 0.0, None), (3.0, 5.0, None)])
def test_a_step_is_cut_where_the_gears_minimum_time_runs_out(engaged, held_s, expected):
    """A 1 s step in a gear held 0.4 s of its minimum second ends a piece 0.6 s in: from there
    the driver may shift (or kick down) again, as a fine step would, not a step later. Declutched,
    or held its minimum already (or only just engaged: a whole step to go), nothing is cut."""
    from hevsim.powertrains import conventional

    p = hevsim.load_vehicle(CAR).parameters
    assert p[conventional.P.MIN_TIME_IN_GEAR_S] == 1.0
    state = conventional.initial_state(p, 5.0)
    state[crank.S.ENGAGED_GEAR], state[crank.S.TIME_IN_GEAR_S] = engaged, held_s
    share = crank.settle_share.py_func(p, state, 1.0)
    assert share == pytest.approx(expected, abs=1e-12) if expected is not None else np.isnan(share)
