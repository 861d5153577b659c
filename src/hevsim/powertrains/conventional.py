"""A conventional car: engine → launch clutch → gearbox and final drive → wheels. The engine
drives the accessories and may warm up from cold (``crank.warm_up``); there is no traction battery.

Two descriptions of the drivetrain share this evaluator:

* ``manual``: the engine on its measured fuel map (speed × torque), a manual gearbox with a
  loss map, and a dry clutch that slips at launch with the engine at its launch speed (the
  gear is the control);
* ``lumped`` (NREL FASTSim's conventional model): the engine's efficiency as a function of its
  output power only and one constant drivetrain efficiency; engine speed is not modelled, and
  with no engine drag all braking is by the friction brakes.
"""

from __future__ import annotations

import math
import numpy as np

from ..components import engine, transmission
from ..jit import compiled, inlined
from . import crank
from .crank import CRANK_LIMITS, CRANK_MODES, CRANK_PARAMETERS, CRANK_POINT, CRANK_STATE
from .declaration import Declaration
from .loop import clear, compile_strategy


# the crank's tables, then the grid of the lumped engine's efficiency curve and its values
Maps = crank.crank_maps(__name__, "power_fraction", "power_efficiency")


DECLARATION = crank.extends_crank(Declaration(
    kind="conventional", module=__name__,
    parameters=CRANK_PARAMETERS + ("engine_max_power_w", "lumped", "drivetrain_efficiency"),
    point=CRANK_POINT,
    state=CRANK_STATE,
    modes=CRANK_MODES,
    limits=CRANK_LIMITS + ("engine_power",),
    controls=("gear",),  # 1-based, as in the trace
    engine_on_modes=("idle", "launch", "drive", "fuel_cut"),  # no stop-start: the engine runs throughout
), Maps)
P, Pt, S, U = DECLARATION.P, DECLARATION.Pt, DECLARATION.S, DECLARATION.U
ENGINE_POWER = DECLARATION.limits.index("engine_power")
POWER_CURVE_CELL = crank.CRANK_CELLS  # the crank's look-ups, then the lumped engine's efficiency curve
CELLS = POWER_CURVE_CELL + 1


@inlined
def evaluate(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, u: np.ndarray, state, dt_s: float,
             point: np.ndarray, cells: np.ndarray) -> bool:
    """The operating point that delivers ``wheel_torque_nm`` at ``wheel_speed_rad_s`` in gear
    ``u[U.GEAR]`` (from 1), written to ``point``; False if the engine cannot deliver that torque
    (``point`` then holds the most it can). Braking harder than the engine drags is left to
    the friction brakes: the wheel torque delivered is then above the one asked."""
    clear(point)
    if p[P.LUMPED] > 0.0:
        return lumped(p, maps, wheel_speed_rad_s, wheel_torque_nm, state, point, cells)
    gear = int(u[U.GEAR]) - 1
    no_machine = (maps.engine_speed_rad_s, maps.engine_full_load_nm, 0.0)  # a zero torque scale: none on the crank
    m = crank.motion(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, True, 0.0, no_machine, state, dt_s, cells)
    return crank.operating_point(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, m, 0.0, 0.0, state, dt_s, point,
                                 cells)[0]


@compiled
def lumped(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state, point: np.ndarray,
           cells: np.ndarray) -> bool:
    """FASTSim's conventional car: P_engine = P_wheels/η_drivetrain + P_accessories ≤ P_max, its
    fuel from the efficiency curve at that power, times a cold engine's ``crank.cold_multiplier``."""
    wheel_w = max(wheel_torque_nm * wheel_speed_rad_s, 0.0)  # no engine braking in this model
    input_w = transmission.lumped_input_power(wheel_w, p[P.DRIVETRAIN_EFFICIENCY])
    accessory = p[P.ACCESSORY_MECHANICAL_W]
    feasible = input_w + accessory <= p[P.ENGINE_MAX_POWER_W]
    if not feasible:
        input_w = max(p[P.ENGINE_MAX_POWER_W] - accessory, 0.0)
        wheel_w = input_w * p[P.DRIVETRAIN_EFFICIENCY]
        point[Pt.LIMIT] = ENGINE_POWER
    shaft_w = input_w + accessory
    warm_fuel_g_s, cells[POWER_CURVE_CELL] = engine.fuel_rate_of_power(
        shaft_w, p[P.ENGINE_MAX_POWER_W], maps.power_fraction, maps.power_efficiency, p[P.FUEL_LHV_J_PER_G],
        cells[POWER_CURVE_CELL])
    fuel_g_s = warm_fuel_g_s * crank.cold_multiplier(p, state)
    fuel_w = fuel_g_s * p[P.FUEL_LHV_J_PER_G]
    delivered_nm = wheel_w / wheel_speed_rad_s if wheel_speed_rad_s > 0.0 else 0.0
    point[Pt.WHEEL_TORQUE_NM] = min(delivered_nm, wheel_torque_nm) if wheel_torque_nm >= 0.0 else 0.0
    point[Pt.MODE] = crank.DRIVE if input_w > 0.0 else crank.IDLE
    point[Pt.FUEL_RATE_G_S] = fuel_g_s
    point[Pt.COLD_EXTRA_FUEL_RATE_G_S] = fuel_g_s - warm_fuel_g_s
    point[Pt.FUEL_W] = fuel_w
    point[Pt.ACCESSORY_W] = accessory
    point[Pt.ENGINE_SPEED_RAD_S] = math.nan  # not modelled
    point[Pt.ENGINE_TORQUE_NM] = math.nan
    point[Pt.GEARBOX_INPUT_TORQUE_NM] = math.nan
    point[Pt.ENGINE_LOSS_W] = fuel_w - shaft_w
    point[Pt.GEARBOX_LOSS_W] = input_w - point[Pt.WHEEL_TORQUE_NM] * wheel_speed_rad_s
    return feasible


@inlined
def shift_schedule(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float, u: np.ndarray,
                   point: np.ndarray, cells: np.ndarray) -> None:
    """The gear of the speed schedule (``crank.scheduled_gear``). If the engine cannot deliver
    the torque asked there, the driver kicks down to the highest lower gear that can, or else to
    the one that gives the most. Leaves the gear in ``u`` and its operating point, with why the
    gear changed (``crank.record_shift``), in ``point``."""
    gear, settled, reason = crank.scheduled_gear(p, maps, wheel_speed_rad_s, wheel_torque_nm, state)
    kick_down(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, settled, state, dt_s, u, point, cells)
    crank.record_shift(state, gear, reason, point)


@inlined
def kick_down(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, gear: int, settled: bool, state,
              dt_s: float, u: np.ndarray, point: np.ndarray, cells: np.ndarray) -> None:
    """``gear`` (0-based) if the engine delivers there or the driver may not shift now; else the
    highest lower gear that delivers, or the one that gives the most, its point in ``point``."""
    best, most = gear, -np.inf
    for candidate in range(gear, -2, -1):  # after the first gear (-1), the best again: one call site
        u[U.GEAR] = (candidate if candidate >= 0 else best) + 1
        if evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells) or not settled \
                or candidate < 0:
            return
        if point[Pt.WHEEL_TORQUE_NM] > most:
            best, most = candidate, point[Pt.WHEEL_TORQUE_NM]


@inlined
def shift_boundary(p, maps, state, v: float, v_next: float, dt_s: float) -> float:
    """Where a gear or the clutch changes (``crank.crank_boundary``); nowhere in the lumped model."""
    return np.nan if p[P.LUMPED] > 0.0 else crank.crank_boundary(p, maps, state, v, v_next, dt_s)


@inlined
def advance(p, maps, state, point: np.ndarray, dt_s: float) -> None:
    """The crank's state and the engine's temperature move on (``crank.advance``); the lumped
    model has only the temperature."""
    if p[P.LUMPED] > 0.0:
        crank.warm_up(p, maps, state, point, dt_s)
    else:
        crank.advance(p, maps, state, point, dt_s)


def initial_state(parameters: np.ndarray, speed_mps: float) -> np.ndarray:
    """The engine idling (warm, unless the run says otherwise), declutched, the car at the
    cycle's first speed."""
    idle = 0.0 if parameters[P.LUMPED] > 0.0 else parameters[P.ENGINE_IDLE_SPEED_RAD_S]
    return np.array(crank.initial_state(parameters, idle, speed_mps))


# Does a fuel figure need its battery brought back to where it began (SOC correction)?
CHARGE_SUSTAINING = False
# the kick-down where the gear stops delivering within a step (``crank.gear_crossing``); the lumped
# model has no gear, its points no engaged clutch, and is never cut for it
STRATEGIES = {"shift_schedule": compile_strategy(DECLARATION, shift_schedule, shift_boundary, advance,
                                                 crank.CRANK_MAX_PIECES,
                                                 crossing=crank.gear_crossing(shift_schedule, advance))}


def recharge_efficiency(parameters: np.ndarray) -> float:
    """Not charged from the grid: no wall energy (NaN)."""
    return float("nan")
