"""Shared fixtures: every shipped cycle run once per vehicle and time step, then reused."""

from __future__ import annotations

import functools
import re

import pytest
from hypothesis import HealthCheck, settings

import hevsim

# Property tests (tests/properties): 500 generated cases each by default; a long run with
# `python -m pytest tests/properties --hypothesis-profile=long` (10,000 each).
PROFILE_SETTINGS = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}
settings.register_profile("hevsim", max_examples=500, **PROFILE_SETTINGS)
settings.register_profile("long", max_examples=10_000, **PROFILE_SETTINGS)
settings.load_profile("hevsim")

VEHICLES = ("thesis", "insight2000")
CYCLES = tuple(hevsim.list_cycles())


@functools.cache
def summary(vehicle: str, cycle: str, dt: float = 0.1) -> hevsim.Summary:
    return hevsim.simulate(vehicle, cycle, dt, trace=False).summary


@pytest.fixture(params=[(v, c) for v in VEHICLES for c in CYCLES], ids=lambda vc: f"{vc[0]}-{vc[1]}")
def run(request) -> hevsim.Summary:
    return summary(*request.param)


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist's ``--dist loadgroup`` (pyproject.toml), every test that names a shipped
    vehicle, in its id or as its module's ``VEHICLE``, runs on the one worker that runs that
    vehicle's topology. numba compiles a topology's loops once per process, up to a minute each
    from a cold cache, and two workers sharing tests at random each compiled most of them: on two
    workers the suite took 660 s that way, 353 s grouped."""
    kinds = {name: hevsim.load_vehicle(name).kind for name in hevsim.list_vehicles()}
    vehicle_named = re.compile("|".join(sorted(kinds, key=len, reverse=True)))
    for item in items:
        named = vehicle_named.search(item.nodeid)
        vehicle = named.group() if named else getattr(getattr(item, "module", None), "VEHICLE", None)
        if vehicle in kinds:
            item.add_marker(pytest.mark.xdist_group(kinds[vehicle]))
