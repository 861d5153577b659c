"""Power-management strategies: who supplies the torque the driver asks for.

Each strategy returns ``(engine_on, engine_torque_nm, motor_torque_nm, engine_fills)``: the
torque requests at the crankshaft before the powertrain applies its physical limits (motor
curve, battery power, SOC window). ``engine_fills`` says the engine makes up any assist the
motor cannot give. Torques in N·m, speeds in rad/s (crank) or m/s (vehicle).
"""

from __future__ import annotations

import numpy as np

from ..components.engine import throttle_torque
from ..jit import compiled
from ..powertrains.layout import P


@compiled
def thesis_rules(throttle: float, brake: float, speed_error_mps: float, speed_mps: float,
                 desired_mps: float, gear: int, engine_speed_rad_s: float, full_load_nm: float,
                 closed_throttle_nm: float, motor_max_nm: float, p: np.ndarray) -> tuple[bool, float, float, bool]:
    """The thesis's power-management controller, rule for rule (its eqs. 1–3 and §4.3).

    P_max = P_e,max + P_m,max; P_des = PT·P_max; P_mg = P_des − T_max(ω)·ω.
    Assist when P_mg > 0, Δv > 0, PT > 0.5 and gear > 1: T_m = min(P_mg/ω, T_m,max).
    Regen when P_mg < 0, Δv < 0, PT = 0, v > 16 km/h and PB > 0.05: T_m = −PB·T_m,max.
    The engine runs while the cycle's speed is above zero, its torque set by the throttle.
    """
    engine_on = desired_mps > 0.0
    engine_nm = throttle_torque(throttle, closed_throttle_nm, full_load_nm) if engine_on else 0.0
    power_demand_w = throttle * (p[P.ENGINE_RATED_POWER_W] + p[P.MOTOR_RATED_POWER_W])
    motor_power_w = power_demand_w - full_load_nm * engine_speed_rad_s
    motor_nm = 0.0
    if (motor_power_w > 0.0 and speed_error_mps > 0.0 and throttle > p[P.ASSIST_MIN_THROTTLE]
            and gear > 0 and engine_speed_rad_s > 0.0):
        motor_nm = min(motor_power_w / engine_speed_rad_s, motor_max_nm)
    elif (motor_power_w < 0.0 and speed_error_mps < 0.0 and throttle == 0.0
          and speed_mps > p[P.REGEN_MIN_SPEED_MPS] and brake > p[P.REGEN_MIN_BRAKE]):
        motor_nm = -brake * motor_max_nm
    return engine_on, engine_nm, motor_nm, False


@compiled
def honda_ima(throttle: float, driveline_nm: float, speed_mps: float, desired_mps: float, gear: int,
              full_load_nm: float, closed_throttle_nm: float, motor_max_nm: float, soc: float,
              engine_warm: bool, p: np.ndarray) -> tuple[bool, float, float, bool]:
    """Honda's IMA torque split as ADVISOR fitted it to NREL/ANL tests (PTC_INSIGHT).

    ``driveline_nm`` is the torque the driver asks for at the crankshaft (negative to brake).
    Assist above 25 N·m of driveline torque, except in first gear: T_m = T_dl/11, kept
    between 0.129 and 0.32 of the motor's maximum. Regen below −15 N·m: T_m = 0.7·T_dl, up to
    the generator's maximum, not below 10 mph. The engine supplies the rest; it stops with the
    car, and declutches and stops when decelerating below 4.5 m/s, once warm. Below
    ``CHARGE_BELOW_SOC`` the engine also drives the generator with a torque proportional to
    the SOC deficit (ADVISOR's parallel charge rule, PTC_PAR ``cs_charge_trq``).
    """
    moving = desired_mps > 0.0 or speed_mps > 0.0
    decelerating = throttle == 0.0
    soc_deficit = p[P.CHARGE_BELOW_SOC] - soc
    must_run = not engine_warm or soc <= p[P.SOC_LOW]
    engine_on = must_run or (moving and not (decelerating and speed_mps < p[P.ENGINE_OFF_BELOW_SPEED_MPS]))
    if not engine_on:
        return False, 0.0, 0.0, False

    motor_nm = 0.0
    if driveline_nm > p[P.ASSIST_TORQUE_THRESHOLD_NM] and gear > 0:
        motor_nm = min(max(p[P.ASSIST_SLOPE] * driveline_nm, p[P.ASSIST_MIN_FRACTION] * motor_max_nm),
                       p[P.ASSIST_MAX_FRACTION] * motor_max_nm, driveline_nm)
    elif driveline_nm < p[P.REGEN_TORQUE_THRESHOLD_NM] and speed_mps >= p[P.REGEN_MIN_SPEED_MPS]:
        motor_nm = -min(p[P.REGEN_SLOPE] * -driveline_nm, p[P.REGEN_MAX_FRACTION] * motor_max_nm)
    elif driveline_nm >= 0.0 and soc_deficit > 0.0:
        motor_nm = -min(p[P.CHARGE_TORQUE_PER_SOC_NM] * soc_deficit, p[P.ASSIST_MAX_FRACTION] * motor_max_nm)

    if driveline_nm < 0.0:
        engine_nm = closed_throttle_nm  # decelerating: fuel cut, the engine drags
    else:
        engine_nm = min(max(driveline_nm - motor_nm, closed_throttle_nm), full_load_nm)
    return True, engine_nm, motor_nm, True
