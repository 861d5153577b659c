"""The disk cache of compiled code is keyed by every file that holds compiled code, so that a
cached loop never runs with stale callees (numba itself checks only the defining file); the
same code runs uncompiled for a debugger."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hevsim import jit
from hevsim.components import brakes
from hevsim.powertrains import loop

PACKAGE = Path(jit.__file__).parent


def copy_of_sources(tmp_path: Path) -> Path:
    root = tmp_path / "hevsim"
    root.mkdir()
    shutil.copy(PACKAGE / "jit.py", root / "jit.py")
    for folder in ("components", "powertrains"):
        shutil.copytree(PACKAGE / folder, root / folder, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def test_digest_is_that_of_the_installed_sources():
    assert jit.SOURCES_DIGEST == jit.sources_digest(PACKAGE)


def test_digest_changes_with_any_compiled_file(tmp_path):
    root = copy_of_sources(tmp_path)
    before = jit.sources_digest(root)
    callee = root / "components" / "brakes.py"
    callee.write_text(callee.read_text() + "\n")
    edited = jit.sources_digest(root)
    callee.rename(root / "components" / "brakes_renamed.py")
    assert len({before, edited, jit.sources_digest(root)}) == 3


def test_other_files_leave_the_digest_alone(tmp_path):
    root = copy_of_sources(tmp_path)
    before = jit.sources_digest(root)
    (root / "cli.py").write_text("# not compiled\n")
    assert jit.sources_digest(root) == before


def test_every_compiled_function_is_stamped_with_the_digest():
    for dispatcher in (brakes.friction_force, loop.clear, loop.no_boundary):
        stamp = dispatcher._cache._cache_file._source_stamp
        assert stamp[1] == jit.SOURCES_DIGEST


def test_only_the_same_code_shares_a_symbol_name():
    """numba's machine-code symbols are the qualified name and a per-process counter; two
    closures of one name cached by different processes could otherwise collide when loaded
    together (a thesis loop running the IMA's strategy). Two functions share a symbol only where
    they run the same code on the same captured values."""
    import gc
    import weakref

    from numba.core.registry import CPUDispatcher

    import hevsim  # noqa: F401  (every topology's loops made)
    from hevsim.optimal import dp, guided
    from hevsim.powertrains import TOPOLOGIES

    for topology in TOPOLOGIES.values():  # and the optimisers', with the twins they call (jit.called)
        if hasattr(topology, "candidate"):
            dp.compile_stage_tables(topology)
            guided.standstill_charge_factor(topology)
            for kind in ("ecms", "dp"):
                guided.guided_loops(topology, kind)
    code_of = {}
    for d in gc.get_objects():
        if isinstance(d, weakref.ProxyTypes):
            continue  # (one whose object is gone raises at any look at it: numba's, of a dispatcher collected)
        if isinstance(d, CPUDispatcher) and str(d._uuid).startswith("hevsim:"):
            function = d.py_func
            captured = tuple(str(v._uuid) if hasattr(v, "_uuid") else repr(v)
                             for v in (cell.cell_contents for cell in function.__closure__ or ()))
            name = f"{function.__module__}.{function.__qualname__}"
            assert code_of.setdefault(name, (function.__code__, captured)) == (function.__code__, captured), name
    assert len(code_of) > 50


def test_identifiers_do_not_depend_on_the_order_functions_are_made_in():
    """A process that makes the power split's optimisers first finds the disk cache that one
    which made the Insight's first wrote (numba keys a closure's cache by the identifiers of what
    it captures)."""
    script = ("import sys; from hevsim.powertrains import TOPOLOGIES; from hevsim.optimal import guided;"
              "made = [(t.__name__, k) for t in list(TOPOLOGIES.values())[::int(sys.argv[1])]"
              " if hasattr(t, 'candidate') for k in ('dp', 'ecms')];"
              "print(sorted((name, k, str(guided.guided_loops(sys.modules[name], k).run._uuid)) for name, k in made))")
    made = [subprocess.run([sys.executable, "-c", script, order], capture_output=True, text=True, check=True).stdout
            for order in ("1", "-1")]
    assert made[0] == made[1] and made[0].count("hevsim:") >= 6


def test_the_physics_runs_as_plain_python_under_numba_disable_jit():
    """NUMBA_DISABLE_JIT=1 (numba's switch for stepping through code in a debugger): the same run,
    uncompiled, burns the compiled run's fuel to round-off."""
    run = ("import hevsim; c = hevsim.load_cycle('nycc').segment(0.0, 120.0, name='start');"
           "print(repr(hevsim.simulate('insight2000', c, 1.0, trace=False).summary.fuel_g))")
    plain = subprocess.run([sys.executable, "-c", run], env={**os.environ, "NUMBA_DISABLE_JIT": "1"},
                           capture_output=True, text=True, check=True)
    import hevsim

    start = hevsim.load_cycle("nycc").segment(0.0, 120.0, name="start")
    fuel_g = hevsim.simulate("insight2000", start, 1.0, trace=False).summary.fuel_g
    assert fuel_g > 10.0
    assert float(plain.stdout) == pytest.approx(fuel_g, rel=1e-12)
