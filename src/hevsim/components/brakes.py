"""Friction brakes and brake blending: how much of a braking request the powertrain may take.

Forces in N, speeds in m/s.
"""

from __future__ import annotations

import math

from ..jit import compiled

MPH_PER_MPS = 1.0 / 0.44704


@compiled
def regenerative_share(speed_mps: float, max_share: float, fade_a: float, fade_b_per_mph: float) -> float:
    """Share of a braking request that goes to the powertrain (the rest to the friction
    brakes), 0..1: s = s_max / (1 + a·exp(−b·(v_mph + 1))).

    NREL FASTSim's brake-blending curve (fastsim 2, simdrive.py, ``regen_a`` = 500,
    ``regen_b`` = 0.99 per mph): near s_max above about 10 mph, fading to almost nothing at a
    crawl, where friction brakes stop the car.
    """
    return max_share / (1.0 + fade_a * math.exp(-fade_b_per_mph * (speed_mps * MPH_PER_MPS + 1.0)))


@compiled
def friction_force(force_asked_n: float, powertrain_force_n: float) -> float:
    """Friction brake force, N (≥ 0): what the powertrain delivers at the wheels beyond the force
    asked (braking less than asked, or a flywheel's push); zero when it delivers no more."""
    return max(powertrain_force_n - force_asked_n, 0.0)
