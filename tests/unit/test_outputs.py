"""Every file a command writes is checked before the simulation starts: writable, of a type
hevsim can write, no two outputs on one file, nothing overwritten without --force; one stderr
line naming the option, exit 2 (hevsim.outputs, hevsim.cli)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pandas as pd
import pytest

from hevsim.cycles import csv_reader, cycle_path
from hevsim.outputs import Output, TraceWriter

from ..helpers import in_process


@pytest.fixture
def short_cycle(tmp_path: Path) -> Path:
    path = tmp_path / "short.csv"
    path.write_text("time_s,speed_mps\n0,0\n5,3\n10,5\n15,0\n20,0\n", encoding="utf-8")
    return path


def run_args(cycle: Path | str, *more: str) -> list[str]:
    return ["run", "--vehicle", "thesis", "--cycle", str(cycle), *more]


def refused(args: list[str], capsys, fragment: str) -> None:
    code, out, err = in_process(args, capsys)
    assert code == 2 and out == "", err
    assert err.endswith("\n") and len(err.splitlines()) == 1, err
    assert fragment in err, err


def test_a_plot_suffix_matplotlib_cannot_write(tmp_path: Path, short_cycle: Path, capsys) -> None:
    refused(run_args(short_cycle, "--plot", str(tmp_path / "run.txt")), capsys,
            "run.txt: --plot: expected a plot file name ending in one of")
    assert not (tmp_path / "run.txt").exists()


def test_a_trace_suffix_other_than_csv_or_parquet(tmp_path: Path, short_cycle: Path, capsys) -> None:
    refused(run_args(short_cycle, "--trace", str(tmp_path / "x.png")), capsys,
            "--trace: expected a trace file name ending in one of .csv, .parquet")


def test_trace_and_plot_on_one_file(tmp_path: Path, short_cycle: Path, capsys, monkeypatch) -> None:
    """``--trace x.csv --plot ./x.csv`` would lose one of them; refused whatever the spelling."""
    monkeypatch.chdir(tmp_path)
    refused(run_args(short_cycle, "--trace", "x.svg", "--plot", "x.svg"), capsys, "--trace: expected a trace file")
    refused(run_args(short_cycle, "--trace", "sub/../x.csv", "--plot", "x.csv", "--force"), capsys,
            "--plot: expected a plot file")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
@pytest.mark.parametrize("option", ["--trace", "--plot"])
def test_an_output_onto_a_pipe_or_device_is_refused_even_with_force(tmp_path: Path, short_cycle: Path, capsys,
                                                                    option: str) -> None:
    """The file written had taken the pipe's place (as it would /dev/null's or /dev/stdout's, where
    the folder may be written): nothing reached the reader, and the pipe was gone."""
    pipe = tmp_path / ("pipe.csv" if option == "--trace" else "pipe.png")
    os.mkfifo(pipe)
    refused(run_args(short_cycle, option, str(pipe), "--force"), capsys,
            f"pipe.{pipe.suffix[1:]}: {option}: expected a regular file, not a pipe or device")
    assert pipe.is_fifo()


def test_a_trace_on_the_cycle_it_reads(short_cycle: Path, capsys) -> None:
    before = short_cycle.read_bytes()
    refused(run_args(short_cycle, "--trace", str(short_cycle), "--force"), capsys,
            "--trace: expected a file of its own (it is also --cycle)")
    assert short_cycle.read_bytes() == before


@pytest.mark.parametrize("cycle, shipped", [("udds", "udds"), ("UDDS", "udds"), ("ftp75", "udds"),
                                            ("hwfet_epa", "hwfet")])
def test_a_trace_on_the_shipped_cycle_it_reads(tmp_path: Path, capsys, monkeypatch, cycle: str, shipped: str) -> None:
    """Even with --force: ``--cycle udds --trace .../cycles/data/udds.csv`` had overwritten the
    shipped cycle (the input had been taken for a file ./udds). The shipped files here are copies."""
    data = tmp_path / "data"
    data.mkdir()
    for name in ("udds", "hwfet"):
        shutil.copy(cycle_path(name), data / f"{name}.csv")
    monkeypatch.setattr(csv_reader, "_shipped_data", lambda: data)
    target = data / f"{shipped}.csv"
    before = target.read_bytes()
    refused(["run", "--vehicle", "insight2000", "--cycle", cycle, "--trace", str(target), "--force"], capsys,
            "--trace: expected a file of its own (it is also --cycle)")
    assert target.read_bytes() == before


def package_file(*parts: str) -> Path:
    import hevsim

    return Path(hevsim.__file__).resolve().parent.joinpath(*parts)


@pytest.mark.parametrize("args", [
    # a shipped cycle the run does not read: in an editable install --force had overwritten it
    ["run", "--vehicle", "thesis", "--cycle", "{short}", "--trace", "{package}/cycles/data/nycc.csv", "--force"],
    ["run", "--vehicle", "thesis", "--cycle", "{short}", "--trace", "{package}/vehicles/data/new_trace.csv"],
    ["run", "--vehicle", "thesis", "--cycle", "{short}", "--plot", "{package}/vehicles/thesis.png", "--force"],
    ["batch", "--vehicle", "thesis", "--cycle", "{short}", "--vary", "chassis.mass_kg=900", "--out",
     "{package}/cycles/data/udds.csv", "--force"],
    ["study", "--out", "{package}/report", "--force"],
    ["study", "--out", "{package}", "--force"],
])
def test_no_output_is_written_inside_the_package(short_cycle: Path, capsys, args: list[str]) -> None:
    """Even with --force: hevsim's own cycles, vehicles and tables are not outputs."""
    package = package_file()
    before = {path: path.read_bytes() for path in (package / "cycles" / "data").glob("*.csv")}
    args = [arg.replace("{short}", str(short_cycle)).replace("{package}", str(package)) for arg in args]
    refused(args, capsys, "expected a path outside hevsim's own folder")
    assert all(path.read_bytes() == data for path, data in before.items())
    assert not (package / "vehicles" / "data" / "new_trace.csv").exists() and not (package / "report").exists()


@pytest.mark.parametrize("where, fragment", [
    ("missing/x.csv", "expected a path in an existing folder"),
    ("afile/x.csv", "expected a path through folders only ("),
    ("a_folder", "expected a file name, not a folder"),
    ("n" * 300 + ".csv", "expected a path the file system accepts"),
])
def test_a_trace_that_cannot_be_written_is_refused_before_the_run(tmp_path: Path, short_cycle: Path, capsys,
                                                                  where: str, fragment: str) -> None:
    (tmp_path / "afile").write_text("", encoding="utf-8")
    (tmp_path / "a_folder.csv").mkdir()
    target = tmp_path / (where if where != "a_folder" else "a_folder.csv")
    refused(run_args(short_cycle, "--trace", str(target)), capsys, f"--trace: {fragment}")


@pytest.mark.skipif(not Path("/sys/kernel").is_dir(), reason="no sysfs here")
def test_a_folder_no_one_may_write_in_is_refused_before_the_run(short_cycle: Path, capsys) -> None:
    """sysfs takes no new files, though its permission bits let root write: the run had gone
    ahead and failed only at its end."""
    refused(run_args(short_cycle, "--trace", "/sys/kernel/hevsim_trace.csv"), capsys,
            "/sys/kernel/hevsim_trace.csv: --trace: expected a path in a folder you may write (/sys/kernel is not)")


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_a_read_only_folder(tmp_path: Path, short_cycle: Path, capsys) -> None:
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        refused(run_args(short_cycle, "--trace", str(folder / "x.csv")), capsys, "a path in a folder you may write")
    finally:
        folder.chmod(0o700)


def test_ftp75_plots_are_named_per_phase_checked_and_announced(tmp_path: Path, capsys) -> None:
    """``--plot p.png`` with ftp75 writes p_ftp75_cold.png, ... says so, and keeps them unless --force."""
    plot = tmp_path / "p.png"
    args = ["run", "--vehicle", "insight2000", "--cycle", "FTP75", "--dt", "1", "--plot", str(plot)]
    code, _, err = in_process(args, capsys)
    assert code == 0
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == ["p_ftp75_cold.png", "p_ftp75_hot.png", "p_ftp75_hot_stabilised.png", "p_ftp75_stabilised.png"]
    assert "p_ftp75_cold.png" in err
    stamp = (tmp_path / "p_ftp75_hot.png").stat().st_mtime_ns
    refused(args, capsys, "p_ftp75_cold.png: --plot: expected a file that does not exist yet")
    assert (tmp_path / "p_ftp75_hot.png").stat().st_mtime_ns == stamp


@pytest.mark.parametrize("out, fragment", [
    ("afile", "afile: --out: expected a folder, not an existing file"),
    ("afile/report", "--out: expected a path through folders only"),
    ("full", "--out: expected an empty or new folder (use --force"),
    # a folder that cannot be made (the permission bits pass for root) had been found only after
    # the study, its error blamed on standard output
    ("/proc/hevsim_report", "/proc/hevsim_report: --out: expected a path in a folder you may write (/proc is not)"),
])
def test_study_folder_checked_before_the_study_runs(tmp_path: Path, capsys, out: str, fragment: str) -> None:
    (tmp_path / "afile").write_text("", encoding="utf-8")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "study.md").write_text("", encoding="utf-8")
    refused(["study", "--out", str(tmp_path / out)], capsys, fragment)


@pytest.mark.parametrize("entry, make, fragment", [
    ("plots", lambda path: path.write_text("", encoding="utf-8"), "plots: --out: expected a folder for the plots"),
    ("study.md", Path.mkdir, "study.md: --out: expected a file name, not a folder"),
    ("behaviour.csv", Path.mkdir, "behaviour.csv: --out: expected a file name, not a folder"),
    ("plots/thesis_nycc.png", lambda path: path.mkdir(parents=True), "thesis_nycc.png: --out: expected a file name"),
])
def test_study_folder_whose_entries_the_report_cannot_replace(tmp_path: Path, capsys, monkeypatch, entry: str, make,
                                                              fragment: str) -> None:
    # under --force a file named plots, or a folder named study.md, had stopped the report only once the study had run
    import hevsim.study

    monkeypatch.setattr(hevsim.study, "run_study", lambda dt: pytest.fail("the study ran"))
    (tmp_path / "report").mkdir()
    make(tmp_path / "report" / entry)
    refused(["study", "--out", str(tmp_path / "report"), "--force"], capsys, fragment)


def test_study_makes_no_folder_before_its_arguments_are_checked(tmp_path: Path, capsys) -> None:
    """``--dt 0 --out new/deeper`` had made both folders, then refused the step."""
    refused(["study", "--dt", "0", "--out", str(tmp_path / "new" / "deeper")], capsys, "--dt: expected a time step")
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_trace_written_as_csv_or_parquet(tmp_path: Path, short_cycle: Path, capsys, suffix: str) -> None:
    if suffix == ".parquet":
        pytest.importorskip("pyarrow")
    trace = tmp_path / f"trace{suffix}"
    code, _, err = in_process(run_args(short_cycle, "--trace", str(trace)), capsys)
    assert code == 0, err
    frame = pd.read_csv(trace) if suffix == ".csv" else pd.read_parquet(trace)
    assert len(frame) == 20  # 20 s at the default 1 s
    assert set(frame["mode"].astype(str)) <= {"idle_stop", "launch", "drive", "assist", "regen", "charge",
                                             "fuel_cut", "engine_off", "idle"}


def test_a_failed_run_leaves_the_file_it_would_have_replaced(tmp_path: Path) -> None:
    """The trace goes to a partial file beside the output and replaces it only on success."""
    path = tmp_path / "trace.csv"
    path.write_text("the older trace\n", encoding="utf-8")
    with pytest.raises(RuntimeError), TraceWriter(Output("--trace", path)) as writer:
        writer.write(pd.DataFrame({"time_s": [0.0, 1.0]}))
        raise RuntimeError("the run fails half way")
    assert path.read_text(encoding="utf-8") == "the older trace\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trace.csv"]
    with TraceWriter(Output("--trace", path)) as writer:
        writer.write(pd.DataFrame({"time_s": [0.0, 1.0]}))
        writer.write(pd.DataFrame({"time_s": [2.0]}))
    assert pd.read_csv(path)["time_s"].tolist() == [0.0, 1.0, 2.0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trace.csv"]


def test_the_partial_file_is_a_new_one(tmp_path: Path) -> None:
    """A file of the user's under the old fixed name '.trace.csv.partial' was truncated and
    vanished, and a link there had the trace written into the file it pointed to."""
    path, kept, notes = tmp_path / "trace.csv", tmp_path / "keep.txt", tmp_path / ".other.csv.partial"
    kept.write_text("precious\n", encoding="utf-8")
    (tmp_path / ".trace.csv.partial").symlink_to(kept.name)
    notes.write_text("notes\n", encoding="utf-8")
    for output in (path, tmp_path / "other.csv"):
        with TraceWriter(Output("--trace", output)) as writer:
            writer.write(pd.DataFrame({"time_s": [0.0, 1.0]}))
    assert kept.read_text(encoding="utf-8") == "precious\n" and notes.read_text(encoding="utf-8") == "notes\n"
    assert not path.is_symlink() and pd.read_csv(path)["time_s"].tolist() == [0.0, 1.0]
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # as a file made there: not mkstemp's private 0600
