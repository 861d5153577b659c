"""Table look-ups used inside the compiled time loop.

Every look-up clamps to the table's edges (a map says nothing outside its grid); the one
deliberate extrapolation, the engine's fuel rate below the lowest measured torque, lives in
``engine.fuel_rate``. A grid is two rows (``grid``): its knots, strictly increasing (the loader
checks that), and the reciprocals of its cells' widths.

Step to step an operating point moves little, so each look-up is handed the cell the same
look-up read a step before (``near``) and returns the cell it reads now: the search tries that
cell first, a test the CPU predicts, and bisects only when the point has left it. Pass 0 when
there is no previous look-up. An index computed as (x − x₀)/Δx would sit on the step's chain of
dependent arithmetic and, measured, makes the loop slower, even on the regular grids. Indices
are unsigned inside: numba then skips the negative-index wrap-around on every access.
"""

from __future__ import annotations

import numpy as np

from ..jit import compiled, inlined

ONE = np.uint64(1)
KNOTS, INVERSE_WIDTHS = 0, 1  # the two rows of a grid


def grid(knots) -> np.ndarray:
    """A grid as the look-ups read it: row ``KNOTS`` the strictly increasing knots, row
    ``INVERSE_WIDTHS`` the reciprocal of each cell's width (0 after the last knot), so that
    finding where a point lies in its cell takes a product, not a division."""
    knots = np.asarray(knots, dtype=float)
    inverse_widths = np.zeros_like(knots)
    inverse_widths[:-1] = 1.0 / np.diff(knots)
    return np.stack([knots, inverse_widths])


@compiled
def fraction(grid: np.ndarray, i: np.uint64, x: float) -> float:
    """How far ``x`` lies across cell ``i``: 0 at its lower knot, 1 at its upper."""
    return (x - grid[KNOTS, i]) * grid[INVERSE_WIDTHS, i]


@compiled
def cell(grid: np.ndarray, x: float) -> tuple[int, float]:
    """Index ``i`` of the grid cell holding ``x`` and the fraction ``t`` in [0, 1] across it.

    ``x`` outside the grid is clamped to its first or last point.
    """
    n = grid.shape[1]
    if x <= grid[KNOTS, 0]:
        return 0, 0.0
    if x >= grid[KNOTS, n - 1]:
        return n - 2, 1.0
    low = np.uint64(0)  # invariant: knots[low] <= x < knots[low + size]
    size = np.uint64(n - 1)
    while size > ONE:
        half = size >> ONE
        if grid[KNOTS, low + half] <= x:
            low += half
        size -= half
    return np.int64(low), fraction(grid, low, x)


@compiled
def cell_near(grid: np.ndarray, x: float, i: int) -> tuple[int, float]:
    """``cell`` for an ``x`` that was in cell ``i`` a step ago: that cell is tried first and the
    grid searched only if ``x`` has left it. The result is ``cell``'s: a cell holds the ``x``
    with knots[i] <= x < knots[i + 1], and anything else (the edges too) goes to ``cell``."""
    u = np.uint64(i)
    if grid[KNOTS, u] <= x < grid[KNOTS, u + ONE]:
        return i, fraction(grid, u, x)
    return cell(grid, x)


@compiled
def lerp(values: np.ndarray, i: int, t: float) -> float:
    """``values`` a fraction ``t`` across cell ``i`` of their grid (from ``cell``): one cell
    search serves every curve tabulated on the same grid."""
    u = np.uint64(i)
    return values[u] + t * (values[u + ONE] - values[u])


@compiled
def bilerp(table: np.ndarray, i: int, tx: float, j: int, ty: float) -> float:
    """``table`` fractions ``tx`` and ``ty`` across cell (``i``, ``j``) of its two grids."""
    u, v = np.uint64(i), np.uint64(j)
    low = table[u, v] + ty * (table[u, v + ONE] - table[u, v])
    high = table[u + ONE, v] + ty * (table[u + ONE, v + ONE] - table[u + ONE, v])
    return low + tx * (high - low)


@compiled
def interp1(grid: np.ndarray, values: np.ndarray, x: float, near: int) -> tuple[float, int]:
    """Piecewise-linear ``values(x)`` on ``grid``, clamped at both ends, and the cell it read;
    the search starts at cell ``near`` (see ``cell_near``)."""
    i, t = cell_near(grid, x, near)
    return lerp(values, i, t), i


@inlined
def interp2(x_grid: np.ndarray, y_grid: np.ndarray, table: np.ndarray, x: float, y: float,
            near: tuple[int, int]) -> tuple[float, tuple[int, int]]:
    """Bilinear ``table[x, y]`` (rows along ``x_grid``, columns along ``y_grid``), clamped, and
    the cell (i, j) it read; the search starts at cell ``near``."""
    i, tx = cell_near(x_grid, x, near[0])
    j, ty = cell_near(y_grid, y, near[1])
    return bilerp(table, i, tx, j, ty), (i, j)


@inlined
def interp2_page(x_grid: np.ndarray, y_grid: np.ndarray, tables: np.ndarray, page: int, x: float, y: float,
                 near: tuple[int, int]) -> tuple[float, tuple[int, int]]:
    """Bilinear ``tables[page, x, y]``, clamped, and the cell (i, j) it read: one page of a
    stack of maps (one per gear) without making a view of it."""
    i, tx = cell_near(x_grid, x, near[0])
    j, ty = cell_near(y_grid, y, near[1])
    u, v, k = np.uint64(i), np.uint64(j), np.uint64(page)
    low = tables[k, u, v] + ty * (tables[k, u, v + ONE] - tables[k, u, v])
    high = tables[k, u + ONE, v] + ty * (tables[k, u + ONE, v + ONE] - tables[k, u + ONE, v])
    return low + tx * (high - low), (i, j)
