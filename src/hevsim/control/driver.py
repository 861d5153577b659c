"""Drivers: turn the speed error into throttle and brake pedal positions, both 0..1.

The brake pedal asks for a deceleration force PB·M·g (0..1 g), as in the thesis; the throttle
asks for a fraction of the traction the powertrain can give at this speed and gear.
"""

from __future__ import annotations

from ..jit import compiled


@compiled
def clip01(x: float) -> float:
    return min(max(x, 0.0), 1.0)


@compiled
def proportional(desired_mps: float, speed_mps: float, throttle_gain_s_per_m: float,
                 brake_gain_s_per_m: float) -> tuple[float, float]:
    """The thesis's driver: PT = K_t·Δv when Δv > 0 and the cycle asks to move, else
    PB = K_b·(−Δv); Δv = v_desired − v in m/s, gains in 1/(m/s). Returns (PT, PB)."""
    error = desired_mps - speed_mps
    if error > 0.0:
        throttle = clip01(throttle_gain_s_per_m * error) if desired_mps > 0.0 else 0.0
        return throttle, 0.0
    return 0.0, clip01(-brake_gain_s_per_m * error)


@compiled
def feedforward_pi(desired_mps: float, desired_next_mps: float, speed_mps: float,
                   integral_m: float, dt_s: float, effective_mass_kg: float, mass_kg: float,
                   road_load_n: float, traction_max_n: float, gravity_m_s2: float,
                   proportional_gain_per_s: float, integral_gain_per_s2: float) -> tuple[float, float, float]:
    """Feed-forward plus PI speed follower. Returns (PT, PB, updated ∫Δv dt in m).

    Wanted force F = M_eff·(v_des(t+dt) − v_des(t))/dt + F_road(v) + M·(K_p·Δv + K_i·∫Δv dt):
    the force the cycle's own acceleration and the road load need, corrected by the error.
    PT = F/F_max for F > 0 and PB = −F/(M·g) for F < 0. The integral stops while a pedal is
    saturated (conditional integration), so a step in the cycle such as the WVU 5-peak's
    0→20 mph in one second does not wind it up.
    """
    error = desired_mps - speed_mps
    cycle_acceleration = (desired_next_mps - desired_mps) / dt_s
    force = (effective_mass_kg * cycle_acceleration + road_load_n
             + mass_kg * (proportional_gain_per_s * error + integral_gain_per_s2 * integral_m))
    if desired_mps <= 0.0 and desired_next_mps <= 0.0:
        force = min(force, 0.0)  # parked: hold with the brake, never creep
    if force > 0.0:
        # (the reciprocal first: it can start before the force is known)
        throttle, brake = clip01(force * (1.0 / traction_max_n)) if traction_max_n > 0.0 else 1.0, 0.0
        saturated = force >= traction_max_n
    else:
        throttle, brake = 0.0, clip01(-force / (mass_kg * gravity_m_s2))
        saturated = brake >= 1.0
    if not saturated:
        integral_m += error * dt_s
    return throttle, brake, integral_m
