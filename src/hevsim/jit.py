"""The one compilation setting for every function of the time loop.

Compiled ahead of first use and cached to disk, so a second process loads machine code instead
of recompiling. ``error_model="numpy"`` lets division by zero give inf/nan as in NumPy instead
of raising, which spares a branch on every division in the hot loop; the loop never divides by
a quantity that can be zero without checking it first.

The loop allocates nothing, so it runs without numba's reference-counting runtime
(``_nrt=False``): with it, every array handed to a compiled function inside the loop costs an
atomic increment and decrement. Without it, any allocation in these functions is a compile
error, which keeps the loop allocation-free.

Of the fast-math licences only two are granted: ``arcp``, to multiply by a reciprocal instead of
dividing (hoisted out of the loop when the divisor is a constant of the run), and ``contract``,
to fuse a multiply and an add. Both change results only in the last bits; the NaN and infinity
semantics that the checks rely on are untouched.

``inlined`` is for the functions called once or twice per operating point that LLVM leaves as
calls because they are large. numba passes an array as its fields, so a call that takes a
topology's Maps (twenty arrays) moves some 200 words, a long run of pushes: the Insight's
``evaluate`` took 514 ns with its motion and operating point as calls, 196 ns with them and its
battery limits inlined, and its UDDS run half as long. A function inlined at two call sites is
compiled twice, and inlined into an inlined caller compiles again for each; so the loop asks
the strategy from one site (``loop.piece``'s search for the speed it can reach), and a
strategy tries gear after gear through one call of ``evaluate``. The loop's piece, its attempt,
the strategy, its kick-down and ``evaluate`` are then one function: with the piece, the attempt
and the kick-down as calls, half of a step's time went into pushing their arguments (the
Insight's UDDS run took 1.39 ms, against 0.85 ms, and its loop 58 s to compile, against 50 s).
The same holds for the small functions that read a table or two but are handed all of Maps (a
gear schedule, a battery's state, a machine's efficiency, the crank's state after a step): as
calls, the boundary search alone made some twenty of them per piece of a step. Inlined too,
the Insight's UDDS run went from 0.61 to 0.29 ms of CPU time, a cruising step from 340 to 160 ns,
and its loop from 50 to 75 s to compile (the crank's functions alone: 0.33 ms, 61 s; the IMA's
alone: 0.34 ms, 65 s).
The optimisers, which call ``evaluate`` from several functions, call its ``called`` twin,
compiled once (inlined into the DP's stage tables it cost 55 s of compiling and no speed).
``compiled_parallel`` is for a loop over independent cells, spread over numba's threads (the
DP's stage tables). The time loop is ``compiled_for_threads`` instead: it releases the GIL, so
that a batch's Python threads run its variants side by side through the very function
``simulate`` calls. A numba-parallel loop over it compiled the whole loop again inside it, LLVM
optimising it anew (33 s more for the Insight, the first time a batch ran).

The shared loop is a closure over its topology's compiled functions (``powertrains/loop.py``),
and numba keys a closure's disk cache by its captured values, pickled: a compiled function
pickles with an identifier that is random in every process, so each process would compile the
loop again. Every function compiled here is given an identifier made from its name and a digest
of what it captures instead (the functions it calls, by their identifiers, and its constants),
the same in every process whatever order it makes its functions in: a process that runs one
optimiser on the power split finds the loop that another compiled after the Insight's. (An
identifier numbered in the order of making had missed there, and compiled the loop again.)

numba names a compiled function's machine code by its qualified name and a counter that is
not the same from one process to the next, and every function of a process shares one symbol
table: two closures of one name (a ``drive`` per topology and strategy) compiled in different
processes can be cached under the same symbol, and the process that loads both then calls one
in place of the other. Each closure's qualified name is given its identifier's suffix too, so
that different closures never share a symbol.

numba checks a cached function against the file that defines it, not the files of the functions
it calls, and the loop in ``powertrains/loop.py`` calls every component and topology. Each
cache here is checked against one digest of every file that holds compiled code instead, so an
edit anywhere in them compiles the loop again rather than running it with stale callees.
"""

import functools
import hashlib
import types
from pathlib import Path

from numba import config, njit
from numba.core import serialize
from numba.core.dispatcher import Dispatcher

# fastmath as a dict, not a set: the options are pickled into the cache key, and a set pickles in an
# order that changes with every process's hash seed.
SETTINGS = {"cache": True, "error_model": "numpy", "_nrt": False, "fastmath": {"arcp": True, "contract": True}}
COMPILED_SOURCES = ("jit.py", "components", "powertrains", "optimal")


def sources_digest(root: Path = Path(__file__).parent) -> str:
    """SHA-256 of the files under ``root`` that hold compiled code, names and contents."""
    digest = hashlib.sha256()
    for entry in COMPILED_SOURCES:
        for path in sorted([root / entry] if entry.endswith(".py") else (root / entry).rglob("*.py")):
            digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


SOURCES_DIGEST = sources_digest()


def captures_digest(function) -> str:
    """A digest of the values ``function`` captures; "" for a function that captures nothing."""
    if function.__closure__ is None:
        return ""
    return hashlib.sha256(b"|".join(fingerprint(cell.cell_contents) for cell in function.__closure__)).hexdigest()[:16]


def fingerprint(value) -> bytes:
    """What tells ``value`` apart, the same in every process: a compiled function's identifier
    (which holds what it captures in turn), a constant's repr, anything else pickled as numba
    pickles it for its cache key (pickling a compiled function pickles all it calls, and every
    closure's digest at import had cost a second)."""
    if isinstance(value, Dispatcher):
        return str(value._uuid).encode()
    if isinstance(value, tuple):
        return b"(" + b",".join(fingerprint(inner) for inner in value) + b")"
    if value is None or isinstance(value, bool | int | float | str):
        return f"{type(value).__name__}:{value!r}".encode()
    return serialize.dumps(value)


def _stable(dispatcher, copy: str = ""):
    """``dispatcher`` with an identifier that does not change from one process to the next, and
    a disk cache valid only for the compiled sources it was made from. Closures of one name that
    capture the same values run the same code, and share it. ``copy`` tells a twin (``called``)
    from its original. Under NUMBA_DISABLE_JIT=1 numba hands back the Python function, which runs
    as it is."""
    if config.DISABLE_JIT:
        return dispatcher
    function = dispatcher.py_func
    name = f"{function.__module__}.{function.__qualname__}"
    suffix = f"{captures_digest(function)}{copy}"
    dispatcher._set_uuid(f"hevsim:{name}#{suffix}")
    function.__qualname__ = f"{function.__qualname__}#{suffix}"  # the symbol numba compiles it to
    cache_file = dispatcher._cache._cache_file
    cache_file._source_stamp = (cache_file._source_stamp, SOURCES_DIGEST)
    return dispatcher


def compiled(function):
    return _stable(njit(**SETTINGS)(function))


def inlined(function):
    return _stable(njit(**SETTINGS, inline="always")(function))


def called(dispatcher):
    """``dispatcher``'s function compiled to be called, if it is ``inlined``: for a caller that
    calls it at several sites, each of which would compile it again."""
    if config.DISABLE_JIT or dispatcher.targetoptions.get("inline") != "always":
        return dispatcher
    return _called(dispatcher)


@functools.cache
def _called(dispatcher):
    """A compiled twin of ``dispatcher``'s function: a copy, so that it has a symbol of its own."""
    function = dispatcher.py_func
    twin = types.FunctionType(function.__code__, function.__globals__, function.__name__, function.__defaults__,
                              function.__closure__)
    twin.__module__, twin.__qualname__ = function.__module__, function.__qualname__.rsplit("#", 1)[0]
    return _stable(njit(**SETTINGS)(twin), copy="twin")


def compiled_for_threads(function):
    return _stable(njit(**SETTINGS, nogil=True)(function))


def compiled_parallel(function):
    return _stable(njit(**SETTINGS, parallel=True)(function))
