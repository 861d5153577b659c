"""A run in pieces (hevsim.chunked), its trace streamed, is the one run: the same trace and the
same totals to round-off, whatever the piece length, a car falling behind the trace included."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import hevsim
from hevsim import chunked

from ..helpers import in_process


def streamed(vehicle: str, cycle, dt: float) -> tuple[hevsim.Result, pd.DataFrame, int]:
    pieces = []
    result = hevsim.simulate(vehicle, cycle, dt, trace_to=pieces.append)
    return result, pd.concat(pieces, ignore_index=True), len(pieces)


@pytest.mark.parametrize("vehicle", ["thesis", "insight2000", "advisor_small_conventional", "leaf2016"])
def test_pieces_give_the_one_run(vehicle: str, monkeypatch) -> None:
    """thesis falls behind NYCC and WVU 5-peak: a piece must not end while the car is behind."""
    monkeypatch.setattr(chunked, "CHUNK_STEPS", 300)
    cycle = hevsim.DriveCycle.concatenate("joined", [hevsim.load_cycle(n) for n in ("nycc", "wvu_5peak", "hwfet")])
    whole = hevsim.simulate(vehicle, cycle, 0.1)
    result, trace, pieces = streamed(vehicle, cycle, 0.1)
    assert pieces > 5 and result.trace is None
    numbers = whole.trace.select_dtypes("number").columns
    assert list(trace.columns) == list(whole.trace.columns) and len(trace) == len(whole.trace)
    assert np.allclose(trace[numbers].to_numpy(), whole.trace[numbers].to_numpy(), rtol=1e-12, atol=1e-8)
    assert (trace["mode"] == whole.trace["mode"]).all() and (trace["limit"] == whole.trace["limit"]).all()
    one, many = whole.summary.flat(), result.summary.flat()
    scale = whole.summary.energy_throughput_j
    for key, value in one.items():
        if isinstance(value, float) and np.isnan(value):
            assert np.isnan(many[key]), key
        elif isinstance(value, float) and key.endswith("_j"):
            assert many[key] == pytest.approx(value, rel=1e-12, abs=1e-9 * scale), key
        elif isinstance(value, float):
            assert many[key] == pytest.approx(value, rel=1e-10, abs=1e-9), key
        else:
            assert many[key] == value, key


def test_a_piece_whose_car_is_still_moving_is_run_again_to_a_later_end(monkeypatch) -> None:
    """Offered every sample as an end, the runner must refuse those where the car moves."""
    monkeypatch.setattr(chunked, "CHUNK_STEPS", 200)
    monkeypatch.setattr(chunked, "at_rest_samples", lambda speed: np.arange(1, speed.size))
    cycle = hevsim.load_cycle("nycc").segment(0.0, 150.0)
    whole = hevsim.simulate("insight2000", cycle, 0.1)
    result, trace, pieces = streamed("insight2000", cycle, 0.1)
    assert pieces >= 2
    assert np.allclose(trace["speed_mps"], whole.trace["speed_mps"], rtol=1e-12, atol=1e-12)
    assert result.summary.fuel_g == pytest.approx(whole.summary.fuel_g, rel=1e-12)
    assert result.summary.soc_end == pytest.approx(whole.summary.soc_end, rel=1e-12)


def test_a_piece_ends_only_where_the_trace_stands_still() -> None:
    speed = np.array([0.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 3.0, 0.0])
    rests = chunked.at_rest_samples(speed)
    assert rests.tolist() == [1, 5, 6]
    assert chunked.piece_end(rests, 2, 8) == 5 and chunked.piece_end(rests, 7, 8) == 8


def test_trace_streamed_from_the_command_line(tmp_path, capsys, monkeypatch) -> None:
    """ftp75's four phases (a hybrid's), each streamed, named in a phase column, as a whole trace would be."""
    monkeypatch.setattr(chunked, "CHUNK_STEPS", 1000)
    path = tmp_path / "trace.csv"
    code, _, err = in_process(["run", "--vehicle", "insight2000", "--cycle", "ftp75", "--dt", "0.1", "--trace",
                               str(path)], capsys)
    assert code == 0, err
    frame = pd.read_csv(path)
    assert frame["phase"].drop_duplicates().tolist() == ["ftp75_cold", "ftp75_stabilised", "ftp75_hot",
                                                         "ftp75_hot_stabilised"]
    assert len(frame) == 5050 + 8640 + 5050 + 8640
