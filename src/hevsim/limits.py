"""Bounds on what a run may be asked to do: physically plausible cycles, and a run length that
fits in memory. A value past these is a wrong unit or a typo far more often than a real trace."""

from __future__ import annotations

import os

from .errors import InputError

MAX_SPEED_MPS = 150.0         # 540 km/h: above any road vehicle's top speed
# 10 g between two samples: far above any car's (WVU 5-peak's step to its peak asks 17.9 m/s²,
# the full-throttle runs' demand 90 m/s², which a driver follows as far as the car can); past it,
# the times are in the wrong unit (times in hours give 3,600 times the acceleration).
MAX_ACCELERATION_MPS2 = 100.0
# From rest a road vehicle reaches 5 m/s within 250 s, somewhere at 0.02 m/s² (a laden truck
# manages 0.3): a trace that stands and goes faster yet never changes speed faster than that is
# timed in the wrong unit (a log's milliseconds give a thousandth of its accelerations).
MIN_PEAK_ACCELERATION_MPS2 = 0.02
LAUNCH_SPEED_MPS = 5.0
MAX_GRADE = 0.5                 # rise/run in a cycle file, steeper than any road: a larger value is a wrong unit
MAX_GRADE_ANY = 1.0             # 45°: no cycle at all, the gradeability search's included, goes steeper
DEFAULT_MAX_STEPS = 10_000_000  # 116 days of driving at the 1 s default step, 11.6 at 0.1 s
MAX_STEPS_VARIABLE = "HEVSIM_MAX_STEPS"
# What a step holds while a run goes: the cycle on the step grid and its EPA band (8 floats); a
# trace kept in memory adds one row of its columns (about 70 floats).
BYTES_PER_STEP = 64


# A batch's summary table: about 130 fields per variant (1.3 kB), held in memory for its DataFrame.
DEFAULT_MAX_VARIANTS = 1_000_000
MAX_VARIANTS_VARIABLE = "HEVSIM_MAX_VARIANTS"
BYTES_PER_VARIANT = 1300


# The dynamic programme's tables (``optimal.stages``, ``optimal.solve``) grow with steps × candidates
# × SOC nodes: about 10 kB a step at its default grid, 13 GB for UDDS at a 1 ms step.
DEFAULT_MAX_DP_GB = 4
MAX_DP_GB_VARIABLE = "HEVSIM_MAX_DP_GB"


def max_steps() -> int:
    """The most samples a cycle and steps a run may have: ``DEFAULT_MAX_STEPS`` unless the
    environment variable ``HEVSIM_MAX_STEPS`` raises (or lowers) it."""
    return limit_from(MAX_STEPS_VARIABLE, DEFAULT_MAX_STEPS, 2, "steps")


def max_variants() -> int:
    """The most variants a batch may have: ``DEFAULT_MAX_VARIANTS`` unless ``HEVSIM_MAX_VARIANTS``
    raises (or lowers) it."""
    return limit_from(MAX_VARIANTS_VARIABLE, DEFAULT_MAX_VARIANTS, 1, "variants")


def limit_from(variable: str, default: int, least: int, what: str) -> int:
    """The whole number the environment ``variable`` gives, at least ``least``; ``default`` unset."""
    given = os.environ.get(variable)
    if given is None:
        return default
    try:
        value = int(given)
    except ValueError:
        value = 0
    if value < least:
        raise InputError(variable, "value", f"a whole number of {what} of at least {least}", given)
    return value


def check_variants(source: str, field: str, count: int) -> None:
    """A batch of ``count`` variants within ``max_variants()``; the message says how to raise it."""
    limit = max_variants()
    if count > limit:
        raise InputError(source, field, f"at most {limit:,} variants (their summaries take about "
                                        f"{limit * BYTES_PER_VARIANT / 1e9:.1g} GB; set {MAX_VARIANTS_VARIABLE} "
                                        f"to allow more)", count)


def check_steps(source: str, field: str, count: int) -> None:
    """``count`` samples or steps within ``max_steps()``; the message says how to raise it."""
    limit = max_steps()
    if count > limit:
        raise InputError(source, field, f"at most {limit:,} (about {limit * BYTES_PER_STEP / 1e9:.1g} GB; set "
                                        f"{MAX_STEPS_VARIABLE} to allow more)", count)


def check_dp_memory(source: str, field: str, bytes_needed: float) -> None:
    """The dynamic programme's tables within ``HEVSIM_MAX_DP_GB`` (``DEFAULT_MAX_DP_GB`` unset),
    checked before they are made; the message says how to raise it."""
    limit_gb = limit_from(MAX_DP_GB_VARIABLE, DEFAULT_MAX_DP_GB, 1, "GB")
    if bytes_needed / 1e9 > limit_gb:  # not limit_gb * 1e9: a limit of 400 digits is past any float
        raise InputError(source, field, f"a dynamic programme within {limit_gb} GB (this one needs "
                                        f"{bytes_needed / 1e9:.3g} GB: a longer step or a shorter cycle; set "
                                        f"{MAX_DP_GB_VARIABLE} to allow more)")
