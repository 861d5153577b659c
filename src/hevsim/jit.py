"""The one compilation setting for every function of the time loop.

Compiled ahead of first use and cached to disk, so a second process loads machine code instead
of recompiling. ``error_model="numpy"`` lets division by zero give inf/nan as in NumPy instead
of raising, which spares a branch on every division in the hot loop; the loop never divides by
a quantity that can be zero without checking it first.

The loop allocates nothing, so it runs without numba's reference-counting runtime
(``_nrt=False``): with it, every array handed to a compiled function inside the loop costs an
atomic increment and decrement, about 40 % of a step. Without it, any allocation in these
functions is a compile error, which keeps the loop allocation-free.

Of the fast-math licences only two are granted: ``arcp``, to multiply by a reciprocal instead of
dividing (hoisted out of the loop when the divisor is a constant of the run), and ``contract``,
to fuse a multiply and an add. Both change results only in the last bits; the NaN and infinity
semantics that the checks rely on are untouched.

``inlined`` is for the few functions called in the hot loop that LLVM would leave as calls:
numba then inlines them into their caller, sparing a call that passes each array as seven words.
``compiled_parallel`` is for a loop over independent runs, spread over every core.
"""

from numba import njit

SETTINGS = {"cache": True, "error_model": "numpy", "_nrt": False, "fastmath": {"arcp", "contract"}}
compiled = njit(**SETTINGS)
inlined = njit(**SETTINGS, inline="always")
compiled_parallel = njit(**SETTINGS, parallel=True)
