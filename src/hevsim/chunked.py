"""A long run in pieces, so its trace can go to disk as it is made and a progress bar can move:
memory then grows with a piece, not with the run.

The compiled loop starts each call with the car at the trace's first speed, at distance 0, its
totals zeroed. A piece therefore ends only where the trace has stood still for a step and the
car has stopped with it: the next piece then starts exactly where the one run would be. The
state (SOC, temperatures, times on and off, the gear) and the look-ups' warm-start cells are
carried over in their arrays; the grade grid is shifted by the distance already driven; the
totals are summed (extremes taken) across pieces. A piece whose car has not stopped (it fell
behind the trace) is run again, from its saved state, to the next stop. A cycle that never
stops is one piece."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd
from tqdm import tqdm

from .components.interpolation import KNOTS
from .powertrains.declaration import Declaration
from .results import trace_frame

CHUNK_STEPS = 2_000           # at least this many steps a piece: about 1 MB of trace rows
PROGRESS_MIN_STEPS = 1_000_000  # a bar for runs this long (seconds of computing), on a terminal


def at_rest_samples(speed_mps: np.ndarray) -> np.ndarray:
    """Samples k where the trace has stood still since k − 1: where a piece may end."""
    return np.flatnonzero((speed_mps[1:] == 0.0) & (speed_mps[:-1] == 0.0)) + 1


def piece_end(rests: np.ndarray, earliest: int, last: int) -> int:
    """The first rest at or after ``earliest``, or the cycle's last sample."""
    at = np.searchsorted(rests, earliest)
    return int(rests[at]) if at < rests.size else last


def combine(totals: np.ndarray, piece: np.ndarray, declaration: Declaration) -> None:
    """Add a piece's totals to the run's: sums, but the largest speed error, the state's
    extremes and its value at the end."""
    lay = declaration.layout
    error_max = declaration.totals.index("speed_error_max_mps")
    summed = np.ones(lay.n_totals, dtype=bool)
    summed[[error_max, *range(lay.state_totals_at, lay.state_totals_at + 3 * lay.n_state)]] = False
    totals[summed] += piece[summed]
    totals[error_max] = max(totals[error_max], piece[error_max])
    for s in range(lay.n_state):
        at = lay.state_totals_at + 3 * s
        totals[at], totals[at + 1] = min(totals[at], piece[at]), max(totals[at + 1], piece[at + 1])
        totals[at + 2] = piece[at + 2]


def run_in_pieces(run, declaration: Declaration, parameters: np.ndarray, maps, prepared, dt_s: float,
                  state: np.ndarray, cells: np.ndarray, sink: Callable[[pd.DataFrame], None] | None) -> np.ndarray:
    """The run's totals, the loop called piece by piece with its trace; each piece's trace
    (time and distance those of the whole run) goes to ``sink``, or nowhere (a run kept only for
    its progress bar)."""
    lay, columns = declaration.layout, declaration.columns
    c_speed, c_accel, c_distance = (columns.index(c) for c in ("speed_mps", "acceleration_mps2", "distance_m"))
    speed = np.ascontiguousarray(prepared.uniform.speed_mps)
    last = speed.size - 1
    rests = at_rest_samples(speed)
    totals = None
    start, driven_m = 0, 0.0
    scratch = np.zeros((1, lay.n_scratch))
    with tqdm(total=last, unit="step", leave=False, disable=True if last < PROGRESS_MIN_STEPS else None) as bar:
        while start < last:
            end = piece_end(rests, start + CHUNK_STEPS, last)
            saved_state, saved_cells = state.copy(), cells.copy()
            while True:
                rows, piece = np.zeros((end - start, lay.n_columns)), np.zeros(lay.n_totals)
                grade_grid = prepared.grade_distance_m.copy()
                grade_grid[KNOTS] -= driven_m
                run(parameters[None], maps, speed[start:end + 1], grade_grid, prepared.grade,
                    prepared.band_low_mps[start:end + 1], prepared.band_high_mps[start:end + 1], dt_s, state[None],
                    piece[None], rows, scratch, cells[None], True)
                if end == last or (rows[-1, c_speed] == 0.0 and rows[-1, c_accel] == 0.0):
                    break  # the car has stopped with the trace: the next piece starts where it is
                state[:], cells[:] = saved_state, saved_cells
                end = piece_end(rests, end + 1, last)
            if sink is not None:
                rows[:, c_distance] += driven_m
                frame = trace_frame(rows, declaration)
                frame["time_s"] = (start + np.arange(end - start)) * dt_s + prepared.uniform.time_s[0]
                sink(frame)
            driven_m += piece[declaration.totals.index("distance_m")]
            if totals is None:
                totals = piece
            else:
                combine(totals, piece, declaration)
            bar.update(end - start)
            start = end
    return totals
