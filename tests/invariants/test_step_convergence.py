"""Results do not depend on the step: at the default step every shipped vehicle burns (or, a
BEV, draws from its battery) within 0.5 % of what a 0.01 s step gives, on the city, highway,
New York and aggressive cycles. benchmarks/convergence.py prints the whole table."""

from __future__ import annotations

import functools

import pytest

import hevsim
from hevsim.simulate import CONVERGED_STEP_S

TOLERANCE = 0.005  # the floor this repository holds itself to


def figure(summary: hevsim.Summary) -> float:
    """Fuel; where none is burnt (a BEV, a plug-in on its charge), the battery's net energy."""
    return summary.fuel_g if summary.fuel_g > 0.0 else summary.battery_net_energy_j


CYCLES = ("udds", "hwfet", "nycc", "us06")
CASES = [(vehicle, cycle) for vehicle in hevsim.list_vehicles() for cycle in CYCLES]


@functools.cache
def fine_step(vehicle: str, cycle: str) -> hevsim.Summary:
    return hevsim.simulate(vehicle, cycle, 0.01, trace=False).summary


@pytest.mark.parametrize(("vehicle", "cycle"), CASES)
def test_default_step_gives_the_fine_step_answer(vehicle: str, cycle: str) -> None:
    coarse = hevsim.simulate(vehicle, cycle, trace=False).summary
    fine = fine_step(vehicle, cycle)
    assert coarse.dt_s == CONVERGED_STEP_S
    assert figure(coarse) == pytest.approx(figure(fine), rel=TOLERANCE)
    assert coarse.trace_followed == fine.trace_followed


# At 1 s most vehicles are within the bound too. The misses, measured (benchmarks/convergence.py):
ONE_SECOND_MISSES = {
    ("prius_jpn", "udds"): "the power split's engine and MG1 spin up and down through MG1 at a bounded rate: a 1 s "
                           "step cycles less of their rotating energy, −0.86 %",
    ("prius_jpn", "nycc"): "the power split starts its engine for runs of its 2 s minimum on time; at 1 s their "
                           "timing and the SOC feedback's response to them drift, −2.1 %",
}


@pytest.mark.parametrize(("vehicle", "cycle"), [
    pytest.param(*case, marks=pytest.mark.xfail(strict=True, reason=ONE_SECOND_MISSES[case]))
    if case in ONE_SECOND_MISSES else case for case in CASES])
def test_a_one_second_step_gives_the_fine_step_answer(vehicle: str, cycle: str) -> None:
    coarse = hevsim.simulate(vehicle, cycle, 1.0, trace=False).summary
    assert figure(coarse) == pytest.approx(figure(fine_step(vehicle, cycle)), rel=TOLERANCE)
