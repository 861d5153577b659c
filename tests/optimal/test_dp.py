"""The dynamic programme's recursion: exact against brute force on a problem small enough to
enumerate, and the compiled recursion equal to the plain NumPy one."""

import itertools
import math

import numpy as np
import pytest

import hevsim
from hevsim.optimal import dp

PENALTY_G = 1e3


def tiny_problem(seed: int):
    """3 steps, SOC nodes 0.4, 0.5, 0.6, no resistance: each candidate's power moves SOC by
    exactly one node down (c0), none (c1) or one up (c2), so interpolation is exact."""
    rng = np.random.default_rng(seed)
    steps, dt, capacity_ah, voc = 3, 1.0, 1.0, 100.0
    node_power = 0.1 * 3600.0 * capacity_ah * voc / dt  # W that move SOC by 0.1 in a step
    fuel = rng.uniform(0.1, 2.0, (steps, 2, 3))
    terminal = np.broadcast_to(np.array([node_power, 0.0, -node_power]), (steps, 2, 3)).copy()
    runs_after = rng.integers(0, 2, (steps, 2, 3)).astype(np.int8)
    battery = (np.full(3, voc), np.zeros(3), np.zeros(3), capacity_ah, 1.0, dt)
    return fuel, terminal, runs_after, battery


def brute_force(fuel, terminal, runs_after, start_node: int, target_node: int) -> float:
    """Every control sequence from ``start_node`` with the engine running; a SOC below the grid
    is held at its edge and pays the penalty per unit of SOC beyond, as ``dp.future_cost``; one
    above it ends at its top, free (a full battery stores no more)."""
    best = math.inf
    for sequence in itertools.product(range(3), repeat=fuel.shape[0]):
        node, running, cost = start_node, 1, 0.0
        for k, c in enumerate(sequence):
            cost += fuel[k, running, c]
            node -= int(np.sign(terminal[k, running, c]))
            if node < 0:
                cost += PENALTY_G * 0.1
            node = min(max(node, 0), 2)
            running = runs_after[k, running, c]
        cost += PENALTY_G * 0.1 * max(target_node - node, 0)
        best = min(best, cost)
    return best


@pytest.mark.parametrize("seed", range(8))
def test_dp_equals_brute_force_on_a_tiny_problem(seed):
    fuel, terminal, runs_after, battery = tiny_problem(seed)
    cost = np.empty((4, 2, 3))
    dp.backward(fuel, terminal, runs_after, 0.4, 0.1, *battery, 0.5, PENALTY_G, cost)
    assert cost[0, 1, 1] == pytest.approx(brute_force(fuel, terminal, runs_after, 1, 1), rel=1e-12)


def random_tables(seed: int, steps: int = 40, candidates: int = 9, n_soc: int = 31):
    rng = np.random.default_rng(seed)
    fuel = rng.uniform(0.0, 1.0, (steps, 2, candidates))
    fuel[rng.random(fuel.shape) < 0.1] = np.inf  # candidates that cannot deliver
    terminal = rng.uniform(-8e3, 8e3, (steps, 2, candidates))
    runs_after = rng.integers(0, 2, (steps, 2, candidates)).astype(np.int8)
    voc = np.linspace(140.0, 160.0, n_soc)
    battery = (voc, np.full(n_soc, 0.3), np.full(n_soc, 0.25), 6.0, 0.9, 1.0)
    return fuel, terminal, runs_after, battery


@pytest.mark.parametrize("seed", range(3))
def test_compiled_recursion_equals_the_numpy_one(seed):
    fuel, terminal, runs_after, battery = random_tables(seed)
    compiled = np.empty((fuel.shape[0] + 1, 2, battery[0].size))
    dp.backward(fuel, terminal, runs_after, 0.45, 0.01, *battery, 0.6, PENALTY_G, compiled)
    plain = dp.numpy_backward(fuel, terminal, runs_after, 0.45, 0.01, *battery, 0.6, PENALTY_G)
    np.testing.assert_allclose(compiled, plain, rtol=1e-12, atol=1e-12)


def test_cost_to_go_never_leaks_out_of_an_infeasible_node():
    row = np.array([0.0, np.inf, 1.0])
    assert dp.interpolated(row, 0.5) == math.inf
    assert dp.interpolated(row, 1.5) == math.inf
    assert dp.interpolated(row, 2.0) == 1.0
    assert dp.future_cost(row, -0.5, 0.1, PENALTY_G) == pytest.approx(0.05 * PENALTY_G)


def test_an_optimum_from_the_edge_of_the_window_is_the_one_beside_it():
    """A stage is costed at the initial SOC; at the window's floor evaluate's limit had forbidden
    every discharge of the cycle: the Insight's DP burnt 277.3 g on UDDS from SOC 0.2 against
    265.8 g from 0.201, and from 0.8, the top, it found no control at all."""
    optimum = {soc: hevsim.simulate("insight2000", "udds", 1.0, soc_initial=soc, strategy="dp", trace=False).summary
               for soc in (0.2, 0.201, 0.799, 0.8)}
    for edge, beside in ((0.2, 0.201), (0.8, 0.799)):
        assert optimum[edge].fuel_g == pytest.approx(optimum[beside].fuel_g, rel=0.005)
        assert optimum[edge].optimum["dp_fuel_g"] == pytest.approx(optimum[beside].optimum["dp_fuel_g"], rel=0.005)
    for summary in optimum.values():  # from 0.201 a restart with assist at the floor had reached 0.19996
        assert 0.2 - 1e-9 <= summary.soc_min and summary.soc_max <= 0.8 + 1e-9
