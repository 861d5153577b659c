"""Longitudinal vehicle dynamics: road load, the effective mass, a rotating part's kinetic energy.

Forces in N, speeds in m/s, masses in kg. Grade is rise over run.

The road load on a grade θ is F(v, θ) = A·cos θ + B·v + C·v² + M·g·sin θ (SAE J2263 and
40 CFR 1066.301–1066.315 fit A, B, C to a coast-down on the level). A vehicle gives it either
physically, A = f_r·M·g, B = 0, C = ½·ρ·C_d·A_front (thesis eqs. 23–24), plus the axle's drag
(``axle_loss``), or as those coast-down coefficients; the loop holds both forms in the physical
form's slots (``coast_down_slots``).
"""

from __future__ import annotations

import math

from ..jit import compiled


@compiled
def rolling_resistance(mass_kg: float, gravity_m_s2: float, coefficient: float, grade: float) -> float:
    """R_x = f_r·M·g·cos θ, N (thesis eq. 23, with the normal force on a grade)."""
    return coefficient * mass_kg * gravity_m_s2 / math.sqrt(1.0 + grade * grade)  # cos(atan(grade))


@compiled
def axle_loss(mass_kg: float, torque_nm: float, torque_per_kg_nm: float, wheel_radius_m: float) -> float:
    """(T₀ + k·M)/r, N: the wheels' bearing and brake drag as a torque at the axle that grows with
    the test mass (ADVISOR's wheel model, ``wh_axle_loss_trq`` against ``wh_axle_loss_mass``: the
    WH_SMCAR, WH_INSIGHT and WH_PRIUS_JPN files give 1.6 N·m at 0 kg to 9.6 N·m at 2000 kg). It
    acts, as rolling resistance does, only while the wheels turn; a coast-down's A includes it."""
    return (torque_nm + torque_per_kg_nm * mass_kg) / wheel_radius_m


@compiled
def linear_road_load(speed_mps: float, coefficient_n_per_mps: float) -> float:
    """B·v, N: the coast-down's term proportional to speed (SAE J2263), 0 in the physical form."""
    return coefficient_n_per_mps * speed_mps


@compiled
def aerodynamic_drag(speed_mps: float, air_density_kg_m3: float, drag_coefficient: float,
                     frontal_area_m2: float) -> float:
    """D_a = ½·ρ·A·C_d·v², N (thesis eq. 24)."""
    return 0.5 * air_density_kg_m3 * frontal_area_m2 * drag_coefficient * speed_mps * speed_mps


@compiled
def grade_force(mass_kg: float, gravity_m_s2: float, grade: float) -> float:
    """M·g·sin θ, N; positive uphill."""
    return mass_kg * gravity_m_s2 * grade / math.sqrt(1.0 + grade * grade)  # sin(atan(grade))


@compiled
def effective_mass(mass_kg: float, overall_ratio: float, mass_factor_constant: float,
                   mass_factor_per_ratio_squared: float, wheel_inertia_kg_m2: float,
                   crank_inertia_kg_m2: float, wheel_radius_m: float) -> float:
    """Mass plus rotating inertia reflected to the road, kg.

    M_eff = M·(1 + c₀ + c₂·N²) + (J_wheels + J_crank·N²)/r². The thesis's mass factor
    (eq. 22, M_f = 1.04 + 0.0025·N²) is the empirical first term; a vehicle with known
    inertias sets c₀ = c₂ = 0 and uses the second. J_crank (engine and motor rotor) counts
    only while the clutch is engaged: pass 0 while it slips or is open.
    """
    factor = 1.0 + mass_factor_constant + mass_factor_per_ratio_squared * overall_ratio**2
    rotating = (wheel_inertia_kg_m2 + crank_inertia_kg_m2 * overall_ratio**2) / wheel_radius_m**2
    return mass_kg * factor + rotating


@compiled
def kinetic_change_w(inertia_kg_m2: float, from_rad_s: float, to_rad_s: float, dt_s: float) -> float:
    """½·J·(ω₁² − ω₀²)/dt, W, written as ½·J·(ω₁ − ω₀)·(ω₁ + ω₀)/dt: exactly 0 when the speed is
    unchanged (a fused multiply-add of ω₁² − ω₀² leaves the rounding error of ω₀²)."""
    return 0.5 * inertia_kg_m2 * (to_rad_s - from_rad_s) * (to_rad_s + from_rad_s) / dt_s


def coast_down_slots(a_n: float, b_n_per_mps: float, c_n_per_mps2: float, mass_kg: float, gravity_m_s2: float,
                     air_density_kg_m3: float) -> dict[str, float]:
    """Coast-down coefficients A (N), B (N/(m/s)), C (N/(m/s)²) as the physical form's chassis slots:
    f_r = A/(M·g), C_d·A_front = 2·C/ρ (thesis eqs. 23–24 solved for them; the frontal area
    taken as 1 m²), and B in a slot of its own.

    Each term is exact at the file's own mass and air density. A changed mass (a batch's
    ``chassis.mass_kg``) keeps f_r, so the A term scales with the normal force, as a tyre's
    rolling resistance does; B and C, aerodynamic and speed-dependent, stay as given. A changed
    air density scales C by ρ/ρ_file."""
    return {"rolling_resistance_coefficient": a_n / (mass_kg * gravity_m_s2),
            "drag_coefficient": 2.0 * c_n_per_mps2 / air_density_kg_m3, "frontal_area_m2": 1.0,
            "road_load_linear_n_per_mps": b_n_per_mps}


def coast_down_coefficients(mass_kg: float, gravity_m_s2: float, air_density_kg_m3: float, drag_coefficient: float,
                            frontal_area_m2: float, rolling_resistance_coefficient: float,
                            road_load_linear_n_per_mps: float) -> dict[str, float]:
    """The road load on the level as coast-down coefficients, SI: A = f_r·M·g (N, thesis eq. 23),
    B (N/(m/s)), C = ½·ρ·C_d·A_front (N/(m/s)², eq. 24); the inverse of ``coast_down_slots``."""
    return {"road_load_a_n": rolling_resistance_coefficient * mass_kg * gravity_m_s2,
            "road_load_b_n_per_mps": road_load_linear_n_per_mps,
            "road_load_c_n_per_mps2": 0.5 * air_density_kg_m3 * drag_coefficient * frontal_area_m2}
