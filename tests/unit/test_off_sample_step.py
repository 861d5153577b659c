"""A time step that falls between a cycle's samples drives straight lines across them, a gentler
cycle than the one given: a run warns (``OffSampleStepWarning``) where that loses more than
0.5 % of the cycle's positive kinetic energy (PKE), the tolerance the default step is held to.

Measured: fusion2012 on US06 burnt 1.9 % less at 0.999 s, the thesis car 6.6 % less, than at
0.001 s; US06 on a 0.999 s grid asks 6.7 % less PKE, on a 0.7 s grid 4.3 % less."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import hevsim
from hevsim import DriveCycle, OffSampleStepWarning, load_cycle

from ..helpers import in_process


def fresh(name: str) -> DriveCycle:
    """A shipped cycle as a new object: a cycle is checked once per step, the first time it is run."""
    cycle = load_cycle(name)
    return DriveCycle(name, cycle.time_s, cycle.speed_mps)


def warned(cycle: DriveCycle, dt: float) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        hevsim.simulate("fusion2012", cycle, dt, trace=False)
    return [str(w.message) for w in caught if w.category is OffSampleStepWarning]


@pytest.mark.parametrize(("dt", "lost"), [(0.999, "6.7%"), (0.7, "4.3%"), (0.3, "1.6%")])
def test_a_step_between_the_samples_warns(dt: float, lost: str) -> None:
    messages = warned(fresh("us06"), dt)
    assert len(messages) == 1
    assert f"a step of {dt:g} s falls between its samples (1 s apart)" in messages[0]
    assert f"asks {lost} less kinetic energy" in messages[0] and "\n" not in messages[0]


@pytest.mark.parametrize("dt", [1.0, 0.5, 0.25, 0.2, 0.1, 0.01])
def test_a_step_that_lands_on_every_sample_does_not(dt: float) -> None:
    assert warned(fresh("us06"), dt) == []


def test_steps_over_whole_samples_of_a_log_do_not() -> None:
    """A 10 Hz log run at 1 s lands on every tenth sample: what its noise does is the
    fluctuation check's to tell."""
    time = np.arange(0.0, 600.0, 0.1)
    log = DriveCycle("log", time, 10.0 + 5.0 * np.sin(time / 20.0) ** 2)
    assert warned(log, 1.0) == []


def test_each_step_is_checked_once_per_cycle() -> None:
    cycle = fresh("us06")
    assert len(warned(cycle, 0.7)) == 1
    assert warned(cycle, 0.7) == []
    assert len(warned(cycle, 0.999)) == 1


def test_every_shipped_cycle_at_the_steps_the_tests_use_is_quiet() -> None:
    for name in hevsim.list_cycles():
        for dt in (1.0, 0.5, 0.2, 0.1, 0.05, 0.025, 0.02, 0.01):
            assert warned(fresh(name), dt) == [], (name, dt)


def test_the_command_line_warns_in_one_line(capsys) -> None:
    code, out, err = in_process(["run", "--vehicle", "fusion2012", "--cycle", "us06", "--dt", "0.999"], capsys)
    assert code == 0 and out
    assert err.startswith("hevsim: warning: us06: time_s: a step of 0.999 s falls between its samples")
    assert err.count("\n") == 1
