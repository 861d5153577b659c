"""What every topology declares once, as data, and what is generated from it.

A topology names the slots of its parameter record, of the operating point its ``evaluate``
writes, and of its state, and the names of its modes and limits. From those names alone come
the loop's trace columns, the run totals (every power ``…_w`` integrated to ``…_j``, every
rate ``…_g_s`` to ``…_g``), the summary and the energy balance: adding a loss term to a
topology is adding one name ending in ``_loss_w`` to its point and filling it in ``evaluate``.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from functools import cached_property

# The chassis record opens every topology's parameters, so the loop reads it at fixed slots. The
# coast-down's B (N per m/s) is no key of the physical form's file (components/vehicle.py).
CHASSIS = ("mass_kg", "gravity_m_s2", "air_density_kg_m3", "drag_coefficient", "frontal_area_m2",
           "rolling_resistance_coefficient", "wheel_radius_m", "wheel_inertia_kg_m2", "mass_factor_constant",
           "mass_factor_per_ratio_squared", "road_load_linear_n_per_mps", "axle_loss_torque_nm",
           "axle_loss_torque_per_kg_nm")

# The operating-point slots every topology fills, first and in this order.
COMMON_POINT = ("wheel_torque_nm", "mode", "limit", "fuel_rate_g_s", "fuel_w", "battery_terminal_w",
                "battery_chemical_w", "accessory_w")

# The loop's own signals of a step: the driver, the road load and the car's motion; and the
# battery's terminal power split by sign (out, in, and the part of in that braking gives while the
# car brakes: at most what the powertrain takes from the wheels), each piece's split before the
# step's mean, so that a trace's sums give the summary's energies at any step.
LOOP_COLUMNS = ("time_s", "speed_desired_mps", "speed_mps", "acceleration_mps2", "distance_m", "grade",
                "wheel_torque_asked_nm", "friction_brake_force_n", "friction_brake_loss_w",
                "rolling_resistance_loss_w", "aerodynamic_drag_loss_w", "grade_w", "kinetic_w",
                "battery_terminal_out_w", "battery_terminal_in_w", "battery_in_braking_w")

# Where the energy of a run comes from; every other integrated power is where it goes (a loss, a
# load, or a change of stored energy: kinetic, potential, rotating). Storage terms end in "_w"
# without "_loss".
SOURCES = ("fuel_w", "battery_chemical_w")  # the fuel's heat of combustion (LHV), the cells' energy
# internal flows between two of the balance's terms: the terminal power, and its split by sign
NOT_IN_BALANCE = ("battery_terminal_w", "battery_terminal_out_w", "battery_terminal_in_w", "battery_in_braking_w")

# Run totals besides the integrated flows: how the trace was followed, the battery's charge
# throughput (its current's two signs in A·h, for a topology with a ``battery_current_a``), the engine's
# starts (steps at whose end a state ``engine_running`` is on and at whose start it was off); and,
# appended per topology, the time in each mode and limit, the wheel energy in each mode, the time
# in each gear.
EXTRA_TOTALS = ("distance_m", "speed_error_max_mps", "speed_error_squared_m2_s", "time_outside_band_s",
                "battery_out_ah", "battery_in_ah", "engine_starts")
# Gears with a time total of their own, for a topology with a ``gear`` point slot (0: none
# engaged, or a drivetrain without gears); a higher gear is counted in the last.
MAX_GEARS = 12


def slots(name: str, names: tuple[str, ...], module: str | None = None) -> type[IntEnum]:
    """An IntEnum of ``names`` (upper-cased) numbered from 0: the compiled code's slot indices.
    ``module``: where it is bound, as ``name``, so that it pickles by reference (numba's disk
    cache pickles what the compiled code refers to; a class made at run time would pickle by
    value, differently in every process)."""
    return IntEnum(name, [(n.upper(), i) for i, n in enumerate(names)], module=module, qualname=name)


def integrated_name(column: str) -> str | None:
    """The total a trace column integrates to, or None: ``x_w`` → ``x_j``, ``x_rate_g_s`` → ``x_g``."""
    if column.endswith("_rate_g_s"):
        return column.removesuffix("_rate_g_s") + "_g"
    if column.endswith("_w"):
        return column.removesuffix("_w") + "_j"
    return None


@dataclass(frozen=True)
class Declaration:
    """A topology's slots, named: parameters, operating point, state, modes, limits."""

    kind: str
    parameters: tuple[str, ...]      # after CHASSIS
    point: tuple[str, ...]           # after COMMON_POINT
    state: tuple[str, ...]
    modes: tuple[str, ...]
    limits: tuple[str, ...]          # "none" first
    controls: tuple[str, ...] = ()       # what a strategy chooses each step (the control vector u)
    engine_on_modes: tuple[str, ...] = ()
    internal_flows: tuple[str, ...] = ()  # powers between two components, each side already in the balance
    codes: tuple[tuple[str, tuple[str, ...]], ...] = ()  # point columns of codes besides mode and limit, named
    event: str | None = None  # a point column of codes, non-zero where a piece of a step makes a discrete change
    module: str | None = None             # the topology's module, which binds P, Pt, S and U

    def __post_init__(self) -> None:
        repeated = {c for c in self.columns if self.columns.count(c) > 1}
        if repeated:
            raise ValueError(f"{self.kind}: trace columns declared twice: {sorted(repeated)}")

    @cached_property
    def P(self) -> type[IntEnum]:
        return slots("P", CHASSIS + self.parameters, self.module)

    @cached_property
    def Pt(self) -> type[IntEnum]:
        return slots("Pt", COMMON_POINT + self.point, self.module)

    @cached_property
    def S(self) -> type[IntEnum]:
        return slots("S", self.state or ("unused",), self.module)

    @cached_property
    def columns(self) -> tuple[str, ...]:
        """Trace columns: the loop's, the operating point's, the state at the start of the step,
        the control chosen (``u_…``)."""
        return LOOP_COLUMNS + COMMON_POINT + self.point + self.state + tuple(f"u_{c}" for c in self.controls)

    @cached_property
    def U(self) -> type[IntEnum]:
        return slots("U", self.controls or ("unused",), self.module)

    @cached_property
    def flows(self) -> tuple[str, ...]:
        """The columns integrated over the run."""
        return tuple(c for c in self.columns if integrated_name(c) is not None)

    @cached_property
    def totals(self) -> tuple[str, ...]:
        """Every run total, in the order of the loop's totals vector."""
        return (tuple(integrated_name(c) for c in self.flows) + EXTRA_TOTALS
                + tuple(f"time_in_mode_s.{m}" for m in self.modes)
                + tuple(f"time_at_limit_s.{m}" for m in self.limits)
                + tuple(f"wheel_energy_positive_j.{m}" for m in self.modes)
                + tuple(f"wheel_energy_braking_j.{m}" for m in self.modes)
                + tuple(f"time_in_gear_s.{g}" for g in range(self.gear_slots))
                + tuple(f"{s}_{e}" for s in self.state for e in ("min", "max", "end")))

    @property
    def gear_slots(self) -> int:
        """Gear time totals: gears 0 to MAX_GEARS for a topology with a gear, else none."""
        return MAX_GEARS + 1 if "gear" in self.point else 0

    @cached_property
    def T(self) -> type[IntEnum]:
        return slots("T", tuple(t.replace(".", "__") for t in self.totals))

    @cached_property
    def balance_terms(self) -> tuple[str, ...]:
        """The energy balance's sinks: every integrated power (not the fuel's mass) but the
        sources and the internal flows."""
        skip = {integrated_name(c) for c in SOURCES + NOT_IN_BALANCE + self.internal_flows}
        energies = (integrated_name(c) for c in self.flows if c.endswith("_w"))
        return tuple(name for name in energies if name not in skip)

    @cached_property
    def layout(self) -> Layout:
        """The column numbers the compiled loop needs, as plain ints (numba freezes them)."""
        col = {c: i for i, c in enumerate(self.columns)}
        point_at = col[COMMON_POINT[0]]
        total_at = {name: i for i, name in enumerate(self.totals)}
        return Layout(
            n_columns=len(self.columns), n_totals=len(self.totals), n_flows=len(self.flows),
            point_at=point_at, n_point=len(COMMON_POINT) + len(self.point), state_at=point_at + len(self.Pt),
            n_state=len(self.state), control_at=point_at + len(self.Pt) + len(self.state),
            n_controls=len(self.controls), flow_columns=tuple(col[c] for c in self.flows),
            event_column=col[self.event] if self.event else -1,
            extra_at=len(self.flows), mode_at=len(self.flows) + len(EXTRA_TOTALS),
            limit_at=len(self.flows) + len(EXTRA_TOTALS) + len(self.modes),
            wheel_positive_at=total_at[f"wheel_energy_positive_j.{self.modes[0]}"],
            wheel_braking_at=total_at[f"wheel_energy_braking_j.{self.modes[0]}"],
            gear_at=total_at.get("time_in_gear_s.0", -1), n_gear_slots=self.gear_slots,
            state_totals_at=len(self.totals) - 3 * len(self.state))


@dataclass(frozen=True)
class Layout:
    n_columns: int
    n_totals: int
    n_flows: int
    point_at: int          # first operating-point column of the trace
    n_point: int
    state_at: int          # first state column of the trace
    n_state: int
    control_at: int        # first control column of the trace
    n_controls: int
    flow_columns: tuple[int, ...]
    event_column: int      # the trace column of the declaration's event, −1 if none
    extra_at: int          # first of EXTRA_TOTALS in the totals
    mode_at: int
    limit_at: int
    wheel_positive_at: int  # positive wheel energy in each mode
    wheel_braking_at: int   # braking energy at the wheels in each mode
    gear_at: int            # time in gear 0, then each gear; -1 without a gear
    n_gear_slots: int
    state_totals_at: int   # min, max, end of each state slot

    @property
    def n_scratch(self) -> int:
        """The width of a run's scratch row: a piece's working row and a spare one (``loop.compile_loop``)."""
        return 2 * self.n_columns
