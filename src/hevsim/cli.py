"""The ``hevsim`` command line."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from contextlib import contextmanager
from functools import partial
from pathlib import Path

import numpy as np
from numba.core import event
from tqdm import tqdm

from . import __version__
from .cycles import cycle_path, list_cycles, load_cycle
from .errors import ARGUMENT, InputError, text_of
from .outputs import (TRACE_SUFFIXES, Output, TraceWriter, check_files, check_suffix, phase_paths,
                      plot_suffixes, require_parquet, writing)
from .results import Summary
from .units import J_PER_KWH
from .vehicles import list_vehicles, load_vehicle
from .vehicles.loader import resolve_vehicle_path, tables_of


class Once(argparse._StoreAction):
    """An option of one value, given at most once: argparse keeps the last of two (``--cycle udds
    --cycle hwfet`` ran HWFET alone, ``--dt 0.1 --dt 1`` at 1 s), and which one was meant cannot be told."""

    def __call__(self, parser, namespace, values, option_string=None):
        given = namespace.__dict__.setdefault("_given_once", {})
        if self.dest in given:
            raise argparse.ArgumentError(self, f"expected it once, got {given[self.dest]!r} and {str(values)!r}")
        given[self.dest] = str(values)
        super().__call__(parser, namespace, values, option_string)


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2, like every other bad input, and
    an option of one value is given once (``Once``)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        for name in (None, "store"):
            self.register("action", name, Once)

    def error(self, message: str):  # noqa: D401 - argparse's signature
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


MAX_SWEEP_COUNT = 10_000  # values of one START:STOP:COUNT (the batch bounds the combinations: limits.py)
VEHICLE_HELP = "shipped name (see `hevsim vehicles`) or vehicle JSON file"
DT_HELP = "time step, s (default 1 s, the largest at which results converge)"
SMOOTH_HELP = "drive the cycle's speed and grade averaged over this many seconds (a log's noise)"
STRATEGIES = ("dp", "ecms", "ecms_tuned")  # hevsim.optimal.OPTIMISING_STRATEGIES, without loading the optimisers
SET_HELP = ("a value of the vehicle file changed for this run, such as chassis.mass_kg=936 (repeatable; any value "
            "simulate_batch can vary)")


def build_parser() -> Parser:
    parser = Parser(prog="hevsim", description="Simulate hybrid electric vehicles on drive cycles.")
    parser.add_argument("--version", action="version", version=f"hevsim {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser)

    run = commands.add_parser("run", help="simulate one vehicle on one cycle and print its summary")
    run.add_argument("--vehicle", required=True, help=VEHICLE_HELP)
    run.add_argument("--cycle", required=True,
                     help="shipped name (see `hevsim cycles`), an EPA test (ftp75, hwfet_epa) or a cycle CSV file")
    run.add_argument("--dt", type=float, default=None, help=DT_HELP)
    run.add_argument("--soc-initial", type=float, default=None, help="initial state of charge, 0..1")
    run.add_argument("--smooth", type=float, default=None, metavar="SECONDS", help=SMOOTH_HELP)
    run.add_argument("--format", choices=("table", "json"), default="table")
    run.add_argument("--trace", type=Path,
                     help="write the per-step trace to this file: .csv, or .parquet (needs pyarrow)")
    run.add_argument("--plot", type=Path,
                     help="write plots of the run to this file (.png, .svg, .pdf, ...); for ftp75 one per phase, "
                          "named FILE_ftp75_cold.png and so on")
    run.add_argument("--force", action="store_true", help="overwrite the trace or plot file if it exists")
    run.add_argument("--strategy", choices=STRATEGIES, default=None,
                     help="drive a hybrid by an optimiser instead of its own strategy: dp (the dynamic programme's "
                          "optimum, replayed), ecms (adaptive), ecms_tuned (its factor shot for charge balance)")
    run.add_argument("--compare-optimal", action="store_true",
                     help="print the vehicle's own strategy beside ECMS and the DP optimum, SOC-corrected, "
                          "with each one's gap to the optimum")
    run.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help=SET_HELP)
    run.set_defaults(handler=command_run)

    sweep = commands.add_parser("batch", help="simulate every combination of varied vehicle values on one cycle "
                                              "(a design sweep): a summary row per variant, as CSV")
    sweep.add_argument("--vehicle", required=True, help=VEHICLE_HELP)
    sweep.add_argument("--cycle", required=True, help="shipped name (see `hevsim cycles`) or a cycle CSV file")
    sweep.add_argument("--vary", action="append", required=True, metavar="PATH=VALUES",
                       help="a vehicle value and the values it takes: a list (chassis.mass_kg=900,1000,1100) or "
                            "START:STOP:COUNT, COUNT evenly spaced values from START to STOP (battery.capacity_ah="
                            "4:10:7); repeatable: every combination runs")
    sweep.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                       help="a vehicle value changed for every variant (repeatable)")
    sweep.add_argument("--dt", type=float, default=None, help=DT_HELP)
    sweep.add_argument("--smooth", type=float, default=None, metavar="SECONDS", help=SMOOTH_HELP)
    sweep.add_argument("--strategy", choices=STRATEGIES, default=None,
                       help="drive every variant of a hybrid by an optimiser (dp: each variant's own optimum)")
    sweep.add_argument("--out", type=Path, help="write the table to this file (.csv, or .parquet with pyarrow) "
                                                "instead of standard output")
    sweep.add_argument("--force", action="store_true", help="overwrite the --out file if it exists")
    sweep.set_defaults(handler=command_batch)

    perf = commands.add_parser("perf", help="full-throttle performance: acceleration, passing, top speed, grade")
    perf.add_argument("--vehicle", required=True, help=VEHICLE_HELP)
    perf.add_argument("--dt", type=float, default=None,
                      help="time step, s (default 0.025 s, at which the figures converge)")
    perf.add_argument("--format", choices=("table", "json"), default="table")
    perf.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help=SET_HELP)
    perf.set_defaults(handler=command_perf)

    study = commands.add_parser("study", help="reproduce the thesis study and validate against the real car")
    study.add_argument("--out", type=Path, default=Path("hevsim-study"), help="report folder (default ./hevsim-study)")
    study.add_argument("--dt", type=float, default=None, help=DT_HELP)
    study.add_argument("--force", action="store_true", help="overwrite an existing report folder")
    study.set_defaults(handler=command_study)

    cycles = commands.add_parser("cycles", help="list the shipped drive cycles with their statistics")
    cycles.set_defaults(handler=command_cycles)

    vehicles = commands.add_parser("vehicles", help="list the shipped vehicles, or print one to copy and edit")
    vehicles.add_argument("--show", metavar="NAME", help="print this vehicle's JSON file")
    vehicles.set_defaults(handler=command_vehicles)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if sys.stdout is None:  # started with it closed (``>&-``): told before a run whose result could not be printed
        print("hevsim: error: standard output: expected a writable output (it is closed)", file=sys.stderr)
        return 1
    try:
        with warnings.catch_warnings(), event.install_listener("numba:compile", CompileNotice()):
            warnings.showwarning = show_warning
            args.handler(args)
        sys.stdout.flush()  # here, not at exit, where a full disk would print a traceback
    except InputError as error:
        print(f"hevsim: error: {error.on_command_line()}", file=sys.stderr)
        return 2
    except Warning as warning:  # a warning made an error (python -W error, PYTHONWARNINGS=error)
        print(f"hevsim: error: {warning}", file=sys.stderr)
        return 2
    except OSError as error:  # the reader left (``| head``) or the output cannot be written (``> /dev/full``)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no traceback at exit either
        if not isinstance(error, BrokenPipeError):
            print(f"hevsim: error: standard output: expected a writable output ({error.strerror or error})",
                  file=sys.stderr)
        return 1
    return 0


COMPILING = "hevsim: compiling the simulation for this machine, once: a few minutes (cached for later runs)"


class CompileNotice(event.Listener):
    """Says once, on a terminal's stderr, that numba is compiling: a powertrain's first run on a
    machine compiles its loop for a minute or more, which would otherwise pass in silence (as
    tqdm's bars, nothing is said to a pipe or a file)."""

    def __init__(self):
        self.told = False

    def on_start(self, _event) -> None:
        if not self.told and sys.stderr.isatty():
            self.told = True
            tqdm.write(COMPILING, file=sys.stderr)

    def on_end(self, _event) -> None:
        pass


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one line, as errors are."""
    print(f"hevsim: warning: {message}", file=sys.stderr)


def cycle_of(args: argparse.Namespace):
    """The cycle ``--cycle`` names, averaged over ``--smooth`` seconds if given."""
    cycle = load_cycle(args.cycle)
    if args.smooth is None:
        return cycle
    try:
        return cycle.smoothed(args.smooth)
    except InputError as error:  # a window out of range is the option's; anything else, the cycle's
        if error.field != "window_s":
            raise
        raise InputError(ARGUMENT, "smooth", error.expected, error.got) from None


def vehicle_of(args: argparse.Namespace):
    """The vehicle ``--vehicle`` names, with each ``--set PATH=VALUE`` applied (``hevsim.variant``)."""
    vehicle = load_vehicle(args.vehicle)
    if not args.set:
        return vehicle
    from .batch import variant

    with named_as("--set"):
        return variant(vehicle, held_values(args), 0)


def held_values(args: argparse.Namespace) -> dict[str, list[float]]:
    """``{path: [value]}`` of each ``--set PATH=VALUE``."""
    return assignments(args.set, "set", "PATH=VALUE with a number, such as chassis.mass_kg=936", one_value)


def assignments(items: list[str], option: str, expected: str, values_of) -> dict[str, list[float]]:
    """``{path: values}`` of ``PATH=TEXT`` items, each path once, ``values_of(TEXT)`` its values
    (None if TEXT is not what ``expected`` says)."""
    chosen = {}
    for item in items:
        path, _, text = (part.strip() for part in item.partition("="))
        values = values_of(text) if path else None
        if values is None:
            raise InputError(ARGUMENT, option, expected, item)
        if path in chosen:
            raise InputError(ARGUMENT, option, f"each path once ({path} is given twice)", item)
        chosen[path] = values
    return chosen


def parsed_number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def one_value(text: str) -> list[float] | None:
    value = parsed_number(text)
    return None if value is None else [value]


def value_list(text: str) -> list[float] | None:
    """The values of ``--vary``: ``a,b,c``, or ``START:STOP:COUNT`` (COUNT ≥ 2 evenly spaced, ends
    included); None if ``text`` is neither."""
    if ":" in text:
        return evenly_spaced(text.split(":"))
    values = [parsed_number(part) for part in text.split(",")]
    return None if not values or None in values else values


def evenly_spaced(parts: list[str]) -> list[float] | None:
    """The values of ``START:STOP:COUNT``; None unless all three are numbers, COUNT a whole one from
    2 to ``MAX_SWEEP_COUNT`` (``inf`` and ``nan`` are no count) and every value finite."""
    numbers = [parsed_number(part) for part in parts]
    if len(numbers) != 3 or None in numbers:
        return None
    start, stop, count = numbers
    if not (count.is_integer() and 2 <= count <= MAX_SWEEP_COUNT):
        return None
    with np.errstate(all="ignore"):  # an infinite end, or ends too far apart to subtract: refused below
        values = np.linspace(start, stop, int(count))
    return values.tolist() if np.isfinite(values).all() else None


@contextmanager
def named_as(option: str):
    """An error the batch finds in an override (it names itself) named as the option that gave it."""
    from .batch import SOURCE as BATCH

    try:
        yield
    except InputError as error:
        if error.source not in (BATCH, "factorial"):
            raise
        raise InputError(option, error.field, error.expected, error.got) from None


@contextmanager
def argument_named_as(option: str):
    """An error in the argument itself (a blank name) named as the option that gave it."""
    try:
        yield
    except InputError as error:
        if error.source != ARGUMENT:
            raise
        raise InputError(ARGUMENT, option, error.expected, error.got) from None


def test_name(cycle: str) -> str | None:
    """The EPA test procedure ``--cycle`` names (any case), if it names one."""
    from .procedures import TESTS

    name = cycle.strip().lower()
    return name if name in TESTS else None


def cycle_file(cycle: str) -> Path:
    """The file a run of ``--cycle`` reads: a shipped cycle's own (a test procedure's), or the path given."""
    from .procedures import TEST_CYCLES

    test = test_name(cycle)
    return cycle_path(TEST_CYCLES[test] if test is not None else cycle)


def input_files(args: argparse.Namespace) -> list[Output]:
    """The files a run reads: the cycle's, the vehicle's and the vehicle's tables."""
    return [Output("--cycle", cycle_file(args.cycle)), Output("--vehicle", resolve_vehicle_path(args.vehicle)),
            *(Output("a table of --vehicle", path) for path in tables_of(args.vehicle))]


def checked_outputs(args: argparse.Namespace, vehicle) -> tuple[Output | None, list[Output]]:
    """The trace and the plot files of a run, every one checked before the run starts."""
    from .procedures import test_phases

    trace = None if args.trace is None else Output("--trace", args.trace)
    plots = []
    if trace is not None:
        check_suffix(trace, TRACE_SUFFIXES, "trace")
        require_parquet(trace)
    if args.plot is not None:
        check_suffix(Output("--plot", args.plot), plot_suffixes(), "plot")
        test = test_name(args.cycle)
        phases = test_phases(test, vehicle) if test is not None else ()
        plots = [Output("--plot", path) for path in phase_paths(args.plot, phases)]
    check_files(([trace] if trace else []) + plots, args.force, input_files(args))
    return trace, plots


def command_run(args: argparse.Namespace) -> None:
    from . import procedures  # numba loads only when a simulation runs
    from .simulate import check_dt

    vehicle = vehicle_of(args)
    check_beside_compare_optimal(args)
    trace, plots = checked_outputs(args, vehicle)
    check_dt(args.dt)
    name = test_name(args.cycle)
    if (args.strategy or args.compare_optimal) and name is not None:
        raise InputError(ARGUMENT, "cycle", "a single cycle for an optimiser (it has no cold-start model)", name)
    if args.smooth is not None and name is not None:
        raise InputError(ARGUMENT, "smooth", "a single cycle to smooth (a test procedure drives its own)", name)
    if args.compare_optimal:
        return compare_optimal(vehicle, cycle_of(args), args.dt, args.soc_initial, args.format)
    run = (partial(procedures.TESTS[name], vehicle, args.dt) if name is not None else
           partial(procedures.single_cycle, vehicle, cycle_of(args), args.dt, strategy=args.strategy))
    if trace is not None and not plots:  # the trace goes to disk as it is made
        with TraceWriter(trace) as writer:
            test = run(trace=False, soc_initial=args.soc_initial,
                       trace_to=partial(write_phase, writer, name == "ftp75"))
    else:  # the plots need the whole trace in memory
        test = run(trace=bool(plots), soc_initial=args.soc_initial)
        if trace is not None:
            with TraceWriter(trace) as writer:
                for result in test.raw:
                    write_phase(writer, len(test.raw) > 1, result.summary.cycle, result.trace)
    if plots:
        write_plots(test, vehicle, plots)
    if args.format == "json":
        print(json.dumps(finite_or_null(test.to_dict()), indent=2, allow_nan=False))
    else:
        print(report_table(test))


# What --compare-optimal, running every strategy without a trace, cannot take beside it, and why.
NOT_WITH_COMPARE_OPTIMAL = {"strategy": "which runs every strategy",
                            "trace": "which keeps no trace (a run with one --strategy writes its own)",
                            "plot": "which draws no plot (a run with one --strategy draws its own)"}


def check_beside_compare_optimal(args: argparse.Namespace) -> None:
    if not args.compare_optimal:
        return
    for option, why in NOT_WITH_COMPARE_OPTIMAL.items():
        given = getattr(args, option)
        if given is not None:
            raise InputError(ARGUMENT, option, f"no --{option} with --compare-optimal, {why}", str(given))


def compare_optimal(vehicle, cycle, dt: float | None, soc_initial: float | None, output_format: str) -> None:
    from .optimality import compare

    table = compare(vehicle, cycle, dt, soc_initial=soc_initial)
    if output_format == "json":
        price = table.attrs["fuel_per_soc_g"]  # g per unit of SOC, the fuel at the start SOC was reckoned at
        rows = [{"strategy": strategy, **row, "fuel_per_soc_g": price}
                for strategy, row in table.to_dict(orient="index").items()]
        print(json.dumps(finite_or_null(rows), indent=2, allow_nan=False))
        return
    print(f"{vehicle.name} on {cycle.name}: fuel brought to the initial SOC at the optimum's price of charge, "
          f"{table.attrs['fuel_per_soc_g']:.1f} g per unit of SOC\n")
    print(f"{'strategy':<12}{'L/100 km':>10}{'mpg (US)':>10}{'fuel g':>9}{'SOC end':>9}{'on trace':>10}"
          f"{'gap to DP':>11}")
    for strategy, row in table.iterrows():
        print(f"{strategy:<12}{row.fuel_l_per_100km:>10.3f}{row.mpg_us:>10.2f}{row.fuel_g:>9.1f}{row.soc_end:>9.4f}"
              f"{'yes' if row.trace_followed else 'NO':>10}{row.gap_to_dp_percent:>+10.2f}%")


def finite_or_null(value):
    """JSON has no NaN or infinity: a figure that does not exist (no engine temperature for a
    vehicle without a thermal model, mpg with no fuel burnt) is written as null."""
    if isinstance(value, dict):
        return {k: finite_or_null(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_null(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_phase(writer: TraceWriter, phased: bool, phase: str, piece) -> None:
    """A piece of a raw run's trace; in a multi-phase test, with the phase it belongs to."""
    writer.write(piece.assign(phase=phase) if phased else piece)


def write_plots(test, vehicle, plots: list[Output]) -> None:
    from .plots import plot_run

    for result, plot in zip(test.raw, plots, strict=True):
        with writing(plot):
            plot_run(result, vehicle, plot.path)
    if len(plots) > 1:
        print(f"hevsim: wrote one plot per phase: {', '.join(str(p.path) for p in plots)}", file=sys.stderr)


def report_table(test) -> str:
    lines = [summary_table(r.summary) for r in test.raw]
    corr = test.correction
    if corr.method == "not_applicable":  # no hybrid battery: nothing to correct
        if test.summary.fuel_g > 0 or len(test.raw) > 1:
            lines.append(f"{'test':<38}  {test.name}\n{'fuel economy':<38}  {number(test.fuel_l_per_100km)} L/100 km, "
                         f"{number(test.mpg_us)} mpg (US)")
        return "\n\n".join(lines)
    lines.append("\n".join([
        f"{'test':<38}  {test.name}",
        f"{'fuel economy, raw':<38}  {number(test.fuel_l_per_100km)} L/100 km, {number(test.mpg_us)} mpg (US)",
        f"{'fuel economy, SOC-corrected':<38}  {number(test.fuel_l_per_100km_soc_corrected)} L/100 km, "
        f"{number(test.mpg_us_soc_corrected)} mpg (US)",
        f"{'SOC correction':<38}  {corr.method.replace('_', ' ')} after {corr.repetitions} repetition(s) from SOC "
        f"{corr.soc_initial:.3f}; {net_battery_text(corr)}",
    ]))
    return "\n\n".join(lines)


def net_battery_text(corr) -> str:
    """The balanced run's net battery energy: a share of its fuel energy, or, with no fuel burnt, in kWh."""
    if math.isnan(corr.net_battery_share_of_fuel):
        return f"net battery {corr.net_battery_energy_j / J_PER_KWH:+.4f} kWh, no fuel burnt (electric only)"
    return f"net battery {100 * corr.net_battery_share_of_fuel:+.2f} % of fuel energy"


def command_batch(args: argparse.Namespace) -> None:
    from .batch import factorial, simulate_batch
    from .simulate import check_dt

    vehicle = vehicle_of(args)
    varied = assignments(args.vary, "vary", "PATH=VALUES: numbers a,b,c or START:STOP:COUNT (COUNT from 2 to "
                         f"{MAX_SWEEP_COUNT}), such as chassis.mass_kg=900:1400:6", value_list)
    both = [item for item in args.set if item.partition("=")[0].strip() in varied]
    if both:
        raise InputError(ARGUMENT, "set", "a path that is not also varied (--vary gives its values)", both[0])
    if test_name(args.cycle) is not None:
        raise InputError(ARGUMENT, "cycle", "a single cycle (a test procedure is run by `hevsim run`)", args.cycle)
    out = None if args.out is None else Output("--out", args.out)
    if out is not None:
        check_suffix(out, TRACE_SUFFIXES, "table")
        require_parquet(out)
        check_files([out], args.force, input_files(args))
    check_dt(args.dt)
    cycle = cycle_of(args)  # not under named_as: a cycle's error names the cycle, even one called "factorial"
    with named_as("--vary"):
        table = simulate_batch(vehicle, cycle, factorial(varied), args.dt, strategy=args.strategy)
    # beside the varied paths, what --set held for every variant: the table then says every value it changed
    for at, (path, (value,)) in enumerate(held_values(args).items(), start=len(varied)):
        table.insert(at, path, value)
    if out is None:
        table.to_csv(sys.stdout, index=False)
        return
    with TraceWriter(out) as writer:
        writer.write(table)
    variants = f"{len(table)} variant{'' if len(table) == 1 else 's'}"
    print(f"wrote {variants} of {vehicle.name} on {table['cycle'].iloc[0]} to {text_of(str(args.out))}")


def command_perf(args: argparse.Namespace) -> None:
    from .performance import performance, performance_table

    figures = performance(vehicle_of(args), args.dt)
    if args.format == "json":
        print(json.dumps(finite_or_null(figures.to_dict()), indent=2, allow_nan=False))
    else:
        print(performance_table(figures))


def command_study(args: argparse.Namespace) -> None:
    from .plots import plot_run
    from .simulate import check_dt
    from .study import check_report_folder, markdown, run_study, write_report

    dt = check_dt(args.dt)  # every argument checked before the folder is made
    out = Output("--out", args.out)
    check_report_folder(out, args.force)
    with writing(out):  # made before the study runs, so that a folder that cannot be is told at once
        args.out.mkdir(parents=True, exist_ok=True)
    study = run_study(dt)
    with writing(out):
        files = write_report(study, args.out, plot_run)
    print(markdown(study))
    print(f"wrote {len(files)} files to {text_of(str(args.out))}/")


def number(value: float, digits: int = 4) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "n/a"  # a figure per distance of a car that did not move
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return f"{value:.{digits}g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.3e}"


def summary_table(s: Summary) -> str:
    has_battery, has_engine = not math.isnan(s.soc_start), s.engine_on_s > 0 or s.fuel_g > 0
    rows = [("vehicle", f"{s.vehicle_name} ({s.powertrain_kind})"), ("cycle", s.cycle), ("time step", f"{s.dt_s:g} s"),
            ("distance", f"{s.distance_m / 1000:.4f} km (cycle {s.cycle_distance_m / 1000:.4f} km)")]
    if has_engine:
        rows += [("fuel", f"{s.fuel_l:.4f} L, {s.fuel_g:.1f} g"),
                 ("fuel economy", f"{number(s.fuel_l_per_100km)} L/100 km, {number(s.mpg_us)} mpg (US)")]
    if has_battery:
        rows.append(("battery energy regenerated by braking", f"{s.energy_regen_braking_j / J_PER_KWH:.4f} kWh"))
        if has_engine:
            rows.append(("battery energy charged by the engine", f"{s.energy_charge_engine_j / J_PER_KWH:.4f} kWh"))
        rows += [
            ("battery energy consumed", f"{s.energy_consumed_j / J_PER_KWH:.4f} kWh "
                                        f"(traction {s.energy_assist_j / J_PER_KWH:.4f}, accessories "
                                        f"{s.energy_accessory_j / J_PER_KWH:.4f})"),
            ("battery energy per distance", f"{number(s.battery_net_kwh_per_100km)} kWh/100 km, "
                                            f"{number(s.battery_net_wh_per_mile)} Wh/mi (net, at its terminals)"),
            ("state of charge", f"{s.soc_start:.3f} -> {s.soc_end:.3f} (min {s.soc_min:.3f}, max {s.soc_max:.3f})"),
            ("battery throughput", battery_throughput(s.behaviour))]
    if not math.isnan(s.wall_energy_j):
        gained = s.energy_balance_j["battery_chemical_j"] < 0.0
        note = "AC: nothing to recharge, the cells ended with more than they began" if gained else "AC, to recharge"
        rows.append(("energy from the wall", f"{s.wall_energy_j / J_PER_KWH:.4f} kWh, {number(s.wall_kwh_per_100km)} "
                                             f"kWh/100 km, {number(s.wall_wh_per_mile)} Wh/mi ({note})"))
    rows += [
        ("wheel energy", f"{s.wheel_energy_positive_j / J_PER_KWH:.4f} kWh out, "
                         f"{s.wheel_energy_braking_j / J_PER_KWH:.4f} kWh braking"),
        ("speed error", f"max {s.speed_error_max_mps:.2f} m/s, RMS {s.speed_error_rms_mps:.3f} m/s, "
                        f"{100 * s.share_outside_epa_band:.1f} % of the time outside the EPA band"),
        ("trace followed", "yes" if s.trace_followed else "NO: the vehicle could not follow this cycle"),
        ("time in each mode", ", ".join(f"{k} {v:.0f} s ({100 * s.behaviour.time_share[k]:.1f} %)"
                                        for k, v in s.time_in_mode_s.items() if v > 0)),
        ("wheel energy out, by mode", percentages(s.behaviour.traction_share)),
        ("wheel braking energy, by mode", percentages(s.behaviour.braking_share)),
    ]
    if s.behaviour.gear_share:
        rows.append(("time in each gear", percentages(s.behaviour.gear_share)))
    if has_engine:
        rows.append(("engine starts", f"{s.behaviour.engine_starts}"))
    rows += [
        ("energy balance residual", f"{s.energy_balance_residual_j:.3g} J "
                                    f"({s.energy_balance_residual_j / max(s.energy_throughput_j, 1.0):.2g} of the "
                                    "energy throughput)"),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def percentages(shares: dict[str, float]) -> str:
    """``name 12.3 %, …`` of the shares of at least 0.05 %; '–' if there are none (no whole)."""
    return ", ".join(f"{k} {100 * v:.1f} %" for k, v in shares.items() if v >= 5e-4) or "–"


def battery_throughput(b) -> str:
    """The battery's energy out and in at its terminals, and its charge where it has a current."""
    energy = f"{b.battery_out_kwh:.4f} kWh out, {b.battery_in_kwh:.4f} kWh in (terminals)"
    if math.isnan(b.battery_out_ah):
        return energy + "; no A·h: a constant-efficiency battery has no current"
    return f"{energy}; {b.battery_out_ah:.3f} A·h out, {b.battery_in_ah:.3f} A·h in"


def command_cycles(args: argparse.Namespace) -> None:
    print(f"{'cycle':<16}{'duration s':>12}{'distance km':>13}{'mean km/h':>11}{'max km/h':>10}")
    for name in list_cycles():
        s = load_cycle(name).stats()
        print(f"{name:<16}{s['duration_s']:>12.0f}{s['distance_m'] / 1000:>13.3f}"
              f"{s['mean_speed_mps'] * 3.6:>11.1f}{s['max_speed_mps'] * 3.6:>10.1f}")
    print("\ntest procedures (--cycle NAME), SOC-corrected:")
    for name, what in TEST_PROCEDURES.items():
        print(f"{name:<16}{what}")


TEST_PROCEDURES = {
    "ftp75": "EPA city test: UDDS bag 1 from a cold engine, bag 2, a 10-minute soak, bag 1 hot (and, for a hybrid, "
             "bag 2 again); weighted 0.43/0.57",
    "hwfet_epa": "EPA highway test: one HWFET to precondition, then the measured HWFET",
}


def command_vehicles(args: argparse.Namespace) -> None:
    if args.show is not None:
        with argument_named_as("show"):
            load_vehicle(args.show)  # a vehicle file, whole and valid: not any file at all
        print(resolve_vehicle_path(args.show).read_text(encoding="utf-8"), end="")
        return
    names = list_vehicles()
    width = max(len(name) for name in names) + 2
    print(f"{'vehicle':<{width}}{'kind':<14}description")
    for name in names:
        vehicle = load_vehicle(name)
        print(f"{name:<{width}}{vehicle.kind:<14}{vehicle.spec.description}")


if __name__ == "__main__":
    sys.exit(main())
