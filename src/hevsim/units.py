"""Unit conversions, in one place. hevsim is SI inside; these are used only at the edges."""

MPS_PER_MPH = 0.44704  # exact, by definition of the international mile
MPS_PER_KMH = 1.0 / 3.6
N_PER_LBF = 4.4482216152605  # exact: the avoirdupois pound, 0.45359237 kg, at standard gravity
M_PER_MILE = 1609.344
L_PER_US_GALLON = 3.785411784  # exact
J_PER_KWH = 3.6e6
RAD_S_PER_RPM = 2.0 * 3.141592653589793 / 60.0
STANDARD_GRAVITY_M_S2 = 9.80665


def polynomial_in_si(coefficients: tuple[float, ...], y_unit_si: float, x_unit_si: float) -> tuple[float, ...]:
    """The coefficients kᵢ of y = Σ kᵢ·xⁱ, y in a unit of ``y_unit_si`` SI units and x in one of
    ``x_unit_si``, for y and x in SI: kᵢ·y_unit/x_unitⁱ (a coast-down's lbf/mph² times
    4.4482216152605/0.44704² is N/(m/s)²)."""
    return tuple(k * y_unit_si / x_unit_si**i for i, k in enumerate(coefficients))
