"""Compiling ahead: the study's runs grouped by topology, a group per worker process."""

import hevsim
from hevsim.compile_ahead import OPTIMISERS, compile_ahead, groups_by_topology
from hevsim.optimality import optimisable_hybrids


def test_every_run_is_in_the_group_of_its_topology():
    vehicles = hevsim.list_vehicles()
    optimised = optimisable_hybrids(vehicles)
    groups = groups_by_topology(vehicles, optimised)
    runs = [run for group in groups for run in group]
    expected = [(v, None) for v in vehicles] + [(v, s) for v in optimised for s in OPTIMISERS]
    assert sorted(runs, key=str) == sorted(expected, key=str)
    kinds = [{hevsim.load_vehicle(v).kind for v, _ in group} for group in groups]
    assert all(len(k) == 1 for k in kinds) and len({k.pop() for k in kinds}) == len(groups)
    assert [len(g) for g in groups] == sorted((len(g) for g in groups), reverse=True)  # the longest start first


def test_one_worker_or_one_group_compiles_nothing_ahead():
    # One process gains nothing: the run compiles what it needs as it goes.
    assert compile_ahead([[("leaf2016", None)], [("fusion2012", None)]], workers=1) == 0
    assert compile_ahead([[("leaf2016", None)]], workers=4) == 0
    assert compile_ahead([], workers=4) == 0
