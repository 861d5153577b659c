"""Battery as an open-circuit voltage behind an internal resistance (the 'Rint' model).

Voc(SOC), and separate discharge and charge resistances R(SOC), are tables from NREL's HPPC
tests of the Insight pack (ADVISOR ESS_NIMH6). The thesis's battery, a constant 144 V with no
resistance, is the same model with a flat Voc and R = 0, so both run through one code path.

Sign convention: current and power positive when discharging. Units: V, A, Ω, W, A·h.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import compiled
from .interpolation import cell_near, lerp


@compiled
def rint_state(tables, soc: float, cells: np.ndarray, cell: int) -> tuple[float, float, float]:
    """(Voc V, R discharging Ω, R charging Ω) at this SOC from a topology's tables (``tables``:
    any record with ``battery_soc``, a ``components.interpolation.grid`` row, and
    ``battery_open_circuit_v``, ``battery_discharge_resistance_ohm``,
    ``battery_charge_resistance_ohm`` on it); the SOC's cell is searched from ``cells[cell]``
    and left there."""
    i, t = cell_near(tables.battery_soc, soc, cells[cell])
    cells[cell] = i
    return (lerp(tables.battery_open_circuit_v, i, t), lerp(tables.battery_discharge_resistance_ohm, i, t),
            lerp(tables.battery_charge_resistance_ohm, i, t))


@compiled
def current(terminal_power_w: float, open_circuit_v: float, resistance_ohm: float) -> float:
    """Current I, A, that delivers terminal power P = Voc·I − R·I².

    I = 2P / (Voc + √(Voc² − 4RP)), the root that tends to P/Voc as R → 0 (no division by R).
    Beyond the matched-load power Voc²/4R the discriminant is clamped at zero; the power
    limits below keep the controller from asking for that.
    """
    discriminant = max(open_circuit_v**2 - 4.0 * resistance_ohm * terminal_power_w, 0.0)
    return 2.0 * terminal_power_w / (open_circuit_v + math.sqrt(discriminant))


@compiled
def discharge_power_limit(open_circuit_v: float, resistance_ohm: float, min_voltage_v: float) -> float:
    """Largest terminal power, W, that keeps the terminal voltage at or above its minimum."""
    if resistance_ohm <= 0.0:
        return math.inf
    # P(I) = (Voc − R·I)·I rises until V = Voc/2; a higher floor caps it earlier.
    floor_v = max(min_voltage_v, 0.5 * open_circuit_v)
    return floor_v * (open_circuit_v - floor_v) / resistance_ohm


@compiled
def charge_power_limit(open_circuit_v: float, resistance_ohm: float, max_voltage_v: float) -> float:
    """Largest charging power magnitude, W, that keeps the terminal voltage at or below its maximum."""
    if resistance_ohm <= 0.0:
        return math.inf
    return max(max_voltage_v * (max_voltage_v - open_circuit_v) / resistance_ohm, 0.0)


@compiled
def soc_window_power_limits(soc: float, soc_min: float, soc_max: float, capacity_ah: float,
                            coulombic_efficiency: float, open_circuit_v: float, r_discharge_ohm: float,
                            r_charge_ohm: float, dt_s: float) -> tuple[float, float]:
    """(largest discharge power, largest charging power magnitude), W at the terminals, that keep
    SOC within [soc_min, soc_max] to the end of a step of ``dt_s``, so no step integrates past
    the window however small the battery.

    The current that takes SOC to an edge in dt_s is I = ΔSOC·3600·Q/dt (divided by the
    coulombic efficiency when charging, ``soc_rate``), at the terminal power (Voc − R·I)·I
    discharging and (Voc + R·I)·I charging. Discharging, that power rises with I only up to the
    matched load I = Voc/2R; a current beyond it is not this limit's to bind (the voltage
    limit binds first): infinity.
    """
    per_share = 3600.0 * capacity_ah / dt_s  # A that move SOC by 1 over the step
    discharge_a = max(soc - soc_min, 0.0) * per_share
    charge_a = max(soc_max - soc, 0.0) * per_share / coulombic_efficiency
    discharge_w = (open_circuit_v - r_discharge_ohm * discharge_a) * discharge_a \
        if 2.0 * r_discharge_ohm * discharge_a < open_circuit_v else math.inf
    return discharge_w, (open_circuit_v + r_charge_ohm * charge_a) * charge_a


SOC_ROUND_OFF = 1e-12  # how far a step held to an edge of its window may land past it by round-off


@compiled
def soc_after(soc: float, change: float, soc_min: float, soc_max: float) -> float:
    """SOC after a step that changes it by ``change``. A step held to an edge of the window
    (``soc_window_power_limits``) lands on it: its current comes back through the inverse of
    the terminal power, whose round-off can cross the edge by 1e-17 and a floor of 0 with it.
    Landing past it by more than ``SOC_ROUND_OFF`` is a fault, left for the invariants to see."""
    after = soc + change
    if soc_min - SOC_ROUND_OFF <= after < soc_min:
        return soc_min
    if soc_max < after <= soc_max + SOC_ROUND_OFF:
        return soc_max
    return after


@compiled
def event_draw(electrical_w: float, open_circuit_v: float, resistance_ohm: float, dt_s: float,
               event_s: float) -> tuple[float, float]:
    """(chemical power W, stored current A), averaged over a step of ``dt_s``, of an event's
    electrical power ``electrical_w`` (an engine start's cranking: its energy over the step),
    drawn over the event's own time ``event_s`` whatever the step, so that its I²R loss does not
    depend on the step: I = P·dt/(t·Voc) while it lasts, P_chem = P·(1 + R·I/Voc) (the loss
    to first order in R·I/Voc; its cross term with the step's other current is neglected)."""
    if electrical_w <= 0.0:
        return 0.0, 0.0
    current_a = electrical_w * dt_s / event_s / open_circuit_v
    chemical_w = electrical_w * (1.0 + resistance_ohm * current_a / open_circuit_v)
    return chemical_w, chemical_w / open_circuit_v


@compiled
def stored(current_a: float, coulombic_efficiency: float) -> float:
    """The charge rate the cells give (> 0) or keep (< 0), A, for a terminal current: charge
    current is stored with the coulombic efficiency (0.905 for the Insight's NiMH, ADVISOR
    ESS_NIMH6); discharge current leaves in full."""
    return current_a if current_a > 0.0 else coulombic_efficiency * current_a


@compiled
def terminal_current(stored_a: float, coulombic_efficiency: float) -> float:
    """The terminal current whose ``stored`` charge rate is ``stored_a``, A."""
    return stored_a if stored_a > 0.0 else stored_a / coulombic_efficiency


@compiled
def soc_rate(current_a: float, capacity_ah: float, coulombic_efficiency: float) -> float:
    """dSOC/dt, 1/s, for a terminal current (``stored``)."""
    return -stored(current_a, coulombic_efficiency) / (3600.0 * capacity_ah)


@compiled
def constant_efficiency_chemical_power(terminal_power_w: float, efficiency_one_way: float) -> float:
    """Power drawn from (> 0) or stored in (< 0) the cells, W, for this terminal power, with a
    constant efficiency each way: P_chem = P/η discharging, P·η charging.

    NREL FASTSim 3's battery (``eff`` one way; the Leaf's 0.9849 = √ of FASTSim 2's round-trip
    0.97). The loss P_chem − P is never negative.
    """
    if terminal_power_w > 0.0:
        return terminal_power_w / efficiency_one_way
    return terminal_power_w * efficiency_one_way


@compiled
def accessory_share_w(accessory_w: float, terminal_w: float) -> float:
    """The part of the electrical accessories' power, W, that the battery carries: all of it
    while it also feeds a machine, what it gives while a generating machine carries the rest,
    none while it charges: min(P_acc, max(P_terminal, 0)). The rest of the battery's output,
    P_out − this, is the machines'."""
    return min(accessory_w, max(terminal_w, 0.0))
