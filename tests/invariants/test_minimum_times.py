"""Every shipped hybrid keeps its engine's minimum on and off times (``control.engine_min_on_s``,
``engine_min_off_s``) on the city, New York, highway and aggressive cycles, at the default step
and at 1 s: no run of the engine, and no stop between two runs, is shorter.

The power split's rules start a stopped engine however short a time ago it stopped where the
battery alone cannot drive the car (``power_split.strategy``), so for it only the minimum on time
is held here."""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim.procedures import parameter

HYBRIDS = ("insight2000", "thesis", "advisor_small_series", "volt2016", "prius_jpn")
OVERRIDES_ITS_OFF_TIME = {"prius_jpn"}
CYCLES = ("udds", "nycc", "hwfet", "us06")


def short_stretches(running: np.ndarray, dt: float, min_on_s: float, min_off_s: float | None) -> list[str]:
    """The interior stretches of ``running`` (whether the engine ran in each step) shorter than
    the minimum time of their state; the first and last stretches are cut by the cycle's ends.
    ``min_off_s`` None: stops are not checked."""
    changes = np.flatnonzero(np.diff(running) != 0) + 1
    found = []
    for start, end in zip(changes[:-1], changes[1:]):
        runs = bool(running[start])
        least = min_on_s if runs else min_off_s
        if least is not None and (end - start) * dt < least - 1e-9:
            found.append(f"{'run' if runs else 'stop'} of {(end - start) * dt:g} s from step {start}")
    return found


def test_a_short_run_is_found() -> None:
    running = np.array([0, 1, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1])
    assert short_stretches(running, 1.0, 2.0, 3.0) == ["stop of 2 s from step 4", "run of 1 s from step 6"]
    assert short_stretches(running, 1.0, 1.0, None) == []


@pytest.mark.parametrize("dt", [None, 1.0])
@pytest.mark.parametrize("cycle", CYCLES)
@pytest.mark.parametrize("vehicle", HYBRIDS)
def test_the_engine_keeps_its_minimum_on_and_off_times(vehicle: str, cycle: str, dt: float | None) -> None:
    v = hevsim.load_vehicle(vehicle)
    result = hevsim.simulate(v, cycle, dt)
    # the state after each step: whether the engine ran in it
    running = result.trace.engine_running.to_numpy()[1:] > 0.5
    min_off = None if vehicle in OVERRIDES_ITS_OFF_TIME else parameter(v, "engine_min_off_s")
    assert short_stretches(running, result.summary.dt_s, parameter(v, "engine_min_on_s"), min_off) == []
