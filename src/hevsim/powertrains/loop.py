"""The one forward-facing loop every topology runs on: driver → strategy (which calls the
topology's ``evaluate``) → brakes → integrate → account.

Each step is evaluated at its mean speed, the midpoint rule: the driver asks the wheels for the
torque that takes the car from this step's speed to the trace's next one, M_eff·(v₁ − v₀)/dt
plus the road load at (v₀ + v₁)/2, and the powertrain delivers it at that mean speed, so fuel,
shaft powers and speeds all belong to the same instant. Where the powertrain cannot deliver it,
the car falls behind: the next speed is then the fastest one it can deliver, found by
bisection, and the point records the limit that bound. Where the powertrain brakes less than
asked, the friction brakes do the rest. Every step is thus the powertrain's own operating point
at the speeds it moves between, so the energy balance closes to round-off without being built
to close: each loss comes from its own model.

Every power is recorded once per step; the totals, the trace and the energy balance are
generated from the topology's declaration (``declaration.py``).
"""

from __future__ import annotations

import numpy as np

from ..components import vehicle
from ..components.interpolation import interp1
from ..jit import compiled
from .declaration import COMMON_POINT, EXTRA_TOTALS, LOOP_COLUMNS, Declaration

# Bisections for a step the powertrain cannot fully drive: from a bracket of at most g·dt, 40
# halvings reach 1e-11 m/s.
MAX_BISECTIONS = 60
SPEED_TOLERANCE_MPS = 1e-11


def compile_loop(declaration: Declaration, strategy, advance, record: bool):
    """The loop for one (topology, strategy), with or without its per-step trace.

    ``strategy(p, maps, wheel_speed_rad_s, wheel_torque_nm, state, dt_s, point, cells) -> u``
    chooses the control, calling the topology's ``evaluate`` as often as it likes, and leaves
    the chosen operating point in ``point``; ``advance(p, maps, state, point, dt_s)`` moves the
    topology's state one step on. The declaration's column numbers are constants of the
    compiled code.
    """
    lay = declaration.layout
    col = {c: i for i, c in enumerate(declaration.columns)}
    c_time, c_des, c_speed, c_accel, c_dist, c_grade, c_asked, c_fric_n, c_fric, c_roll, c_aero, c_grade_w, \
        c_kinetic = (col[c] for c in LOOP_COLUMNS)
    c_wheel, c_mode, c_limit = (col[c] for c in COMMON_POINT[:3])
    c_terminal = col["battery_terminal_w"]
    c_control = lay.n_columns - 1
    point_at, point_end, state_at, n_state = lay.point_at, lay.point_at + lay.n_point, lay.state_at, lay.n_state
    flow_columns = lay.flow_columns
    extra = {name: lay.extra_at + i for i, name in enumerate(EXTRA_TOTALS)}
    t_distance, t_error_max, t_error_sq, t_outside, t_out, t_in, t_in_braking, t_wheel_pos, t_wheel_brake = (
        extra[name] for name in EXTRA_TOTALS)
    mode_at, limit_at, state_totals_at = lay.mode_at, lay.limit_at, lay.state_totals_at

    @compiled
    def attempt(p, maps, v, v_next, distance, dt_s, state, point, cells, grade_distance_m, grade, grade_cell):
        """Ask the powertrain for the step from ``v`` to ``v_next``: the road load at the mean
        speed, where the car is at mid-step, and the force that makes that change. Returns
        (delivered?, u, force asked N, rolling, aerodynamic and grade forces N, grade, cell)."""
        mass, g, rho, cd, area, crr, r, j_wheels = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]
        v_mid = 0.5 * (v + v_next)
        theta, grade_cell = interp1(grade_distance_m, grade, distance + 0.25 * dt_s * (1.5 * v + 0.5 * v_next),
                                    grade_cell)
        f_roll = vehicle.rolling_resistance(mass, g, crr, theta)
        f_aero = vehicle.aerodynamic_drag(v_mid, rho, cd, area)
        f_grade = vehicle.grade_force(mass, g, theta)
        m_eff = vehicle.effective_mass(mass, 0.0, 0.0, 0.0, j_wheels, 0.0, r)
        force_asked = m_eff * (v_next - v) / dt_s + f_roll + f_aero + f_grade
        u = strategy(p, maps, v_mid / r, force_asked * r, state, dt_s, point, cells)
        delivered = point[c_wheel - point_at] / r >= force_asked - 1e-9 * (1.0 + abs(force_asked))
        return delivered, u, force_asked, f_roll, f_aero, f_grade, theta, grade_cell

    @compiled
    def drive(p, maps, speed_desired_mps, grade_distance_m, grade, band_low_mps, band_high_mps, dt_s, state,
              totals, trace, scratch, cells):
        """Drive the cycle sampled every ``dt_s``; ``state`` holds the initial state and is left
        at the final one; ``totals`` is filled; ``trace`` gets a row per step if ``record``
        (else ``scratch``, one row, is written and reused). Nothing is allocated."""
        mass, g, r, j_wheels = p[0], p[1], p[6], p[7]
        m_eff = vehicle.effective_mass(mass, 0.0, 0.0, 0.0, j_wheels, 0.0, r)
        inv_dt = 1.0 / dt_s
        totals[:] = 0.0
        for s in range(n_state):
            totals[state_totals_at + 3 * s] = state[s]
            totals[state_totals_at + 3 * s + 1] = state[s]
        v = speed_desired_mps[0]
        distance = 0.0
        grade_cell = 0

        for k in range(speed_desired_mps.shape[0] - 1):
            row = trace[k] if record else scratch[0]
            point = row[point_at:point_end]
            for s in range(n_state):
                row[state_at + s] = state[s]
            target = speed_desired_mps[k + 1]
            if v <= 0.0 and target <= 0.0:  # parked: the brakes hold the car, no force does work
                u = strategy(p, maps, 0.0, 0.0, state, dt_s, point, cells)
                v_next = accel = force_asked = f_roll = f_aero = f_grade = 0.0
                theta, grade_cell = interp1(grade_distance_m, grade, distance, grade_cell)
                force_pt = point[c_wheel - point_at] / r
                friction = max(vehicle.grade_force(mass, g, theta) - force_pt, 0.0)
                binding = 0.0
            else:
                delivered, u, force_asked, f_roll, f_aero, f_grade, theta, grade_cell = attempt(
                    p, maps, v, target, distance, dt_s, state, point, cells, grade_distance_m, grade, grade_cell)
                v_next = target
                binding = point[c_limit - point_at]
                if not delivered:
                    # Falls behind: the fastest next speed the powertrain can deliver, by bisection
                    # between a hard stop (always deliverable: the brakes take any excess) and the
                    # trace; the step is then the one evaluated at that speed, exactly.
                    low, high = max(v - dt_s * g, 0.0), target
                    for _ in range(MAX_BISECTIONS):
                        v_next = 0.5 * (low + high)
                        delivered = attempt(p, maps, v, v_next, distance, dt_s, state, point, cells,
                                            grade_distance_m, grade, grade_cell)[0]
                        if delivered:
                            low = v_next
                        else:
                            high = v_next
                            binding = point[c_limit - point_at]
                        if high - low <= SPEED_TOLERANCE_MPS * (1.0 + v):
                            break
                    v_next = low
                    delivered, u, force_asked, f_roll, f_aero, f_grade, theta, grade_cell = attempt(
                        p, maps, v, v_next, distance, dt_s, state, point, cells, grade_distance_m, grade, grade_cell)
                force_pt = point[c_wheel - point_at] / r
                friction = max(force_pt - force_asked, 0.0)  # the brakes take whatever the car is not asked for
                if delivered:
                    accel = (force_pt - friction - f_roll - f_aero - f_grade) / m_eff
                    v_next = max(v + accel * dt_s, 0.0)
                else:
                    # Cannot even stop within the step's forces (a hill too steep): it comes to rest,
                    # and the road load, which acts only while the car moves, acts for part of the step.
                    v_next, accel = 0.0, -v * inv_dt
                    excess = m_eff * accel - (force_pt - f_roll - f_aero - f_grade)
                    road = f_roll + f_aero + f_grade
                    share = max(1.0 - excess / road, 0.0) if road > 0.0 else 1.0
                    f_roll, f_aero, f_grade = f_roll * share, f_aero * share, f_grade * share
                point[c_limit - point_at] = binding
            v_mid = 0.5 * (v + v_next)

            row[c_time] = k * dt_s
            row[c_des] = speed_desired_mps[k]
            row[c_speed] = v
            row[c_accel] = accel
            row[c_dist] = distance
            row[c_grade] = theta
            row[c_asked] = force_asked * r
            row[c_fric_n] = friction
            row[c_fric] = friction * v_mid
            row[c_roll] = f_roll * v_mid
            row[c_aero] = f_aero * v_mid
            row[c_grade_w] = f_grade * v_mid
            row[c_kinetic] = m_eff * accel * v_mid
            row[c_control] = u

            for i, c in enumerate(flow_columns):
                totals[i] += row[c] * dt_s
            terminal_w = row[c_terminal]
            if terminal_w > 0.0:
                totals[t_out] += terminal_w * dt_s
            else:
                totals[t_in] -= terminal_w * dt_s
                if force_asked < 0.0:
                    totals[t_in_braking] -= terminal_w * dt_s
            wheel_w = (force_pt - friction) * v_mid
            if wheel_w > 0.0:
                totals[t_wheel_pos] += wheel_w * dt_s
            else:
                totals[t_wheel_brake] -= wheel_w * dt_s
            totals[mode_at + int(row[c_mode])] += dt_s
            totals[limit_at + int(row[c_limit])] += dt_s

            advance(p, maps, state, point, dt_s)
            for s in range(n_state):
                at = state_totals_at + 3 * s
                totals[at] = min(totals[at], state[s])
                totals[at + 1] = max(totals[at + 1], state[s])
            distance += v_mid * dt_s
            v = v_next
            error = speed_desired_mps[k + 1] - v
            totals[t_error_max] = max(totals[t_error_max], abs(error))
            totals[t_error_sq] += error * error * dt_s
            if v < band_low_mps[k + 1] or v > band_high_mps[k + 1]:
                totals[t_outside] += dt_s

        totals[t_distance] = distance
        for s in range(n_state):
            totals[state_totals_at + 3 * s + 2] = state[s]

    return drive


def grade_by_distance(cycle_distance_m: np.ndarray, grade: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cycle's grade as a function of the distance along it (a grid and its values), so
    that a car behind the trace meets each hill where it is, not when the trace gets there.
    Stretches where the trace stands still repeat a distance; the first grade there is kept."""
    from ..components.interpolation import grid

    distance, first = np.unique(cycle_distance_m, return_index=True)
    if distance.size < 2:
        return grid([0.0, 1.0]), np.full(2, grade[0] if grade.size else 0.0)
    return grid(distance), np.ascontiguousarray(grade[first])

