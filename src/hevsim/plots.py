"""A one-page picture of a run: speed, SOC, fuel, battery energy, modes and engine operating points.

Uses matplotlib's object API with the Agg canvas, so it never touches a user's pyplot session.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from .components.interpolation import KNOTS
from .powertrains import TOPOLOGIES
from .results import Result
from .simulate import epa_band
from .units import J_PER_KWH, MPS_PER_KMH, RAD_S_PER_RPM

# Okabe & Ito (2008), a palette that stays distinguishable with the common colour-vision deficiencies;
# by mode name, for every topology's modes.
MODE_STYLE = {
    "idle_stop": ("idle stop", "#BBBBBB"), "stopped": ("stopped", "#BBBBBB"),
    "engine_off": ("engine off", "#56B4E9"), "coast": ("coast", "#56B4E9"),
    "idle": ("idle", "#F0E442"), "launch": ("launch (clutch slipping)", "#999933"),
    "drive": ("drive", "#0072B2"), "assist": ("assist", "#D55E00"),
    "charge": ("charge", "#CC79A7"), "regen": ("regen", "#009E73"),
    "fuel_cut": ("fuel cut", "#E69F00"),
    "electric": ("electric", "#56B4E9"), "hybrid": ("hybrid", "#0072B2"),
    "hybrid_braking": ("hybrid, braking", "#E69F00"), "standstill_charge": ("charging at rest", "#CC79A7"),
    "genset_stopped": ("genset, at rest", "#F0E442"), "genset_drive": ("genset, driving", "#0072B2"),
    "genset_regen": ("genset, braking", "#E69F00"),
}
BLUE, ORANGE, GREEN, VERMILLION, PURPLE = "#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7"
SIDE_LEGEND = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": 9, "frameon": False}


def trace_dt(trace, fallback_s: float) -> float:
    """The trace's time step, s (the fallback when it has a single row)."""
    steps = np.diff(trace["time_s"].to_numpy())
    return float(np.median(steps)) if steps.size else float(fallback_s)


def cumulative(rate: np.ndarray, dt_s: float) -> np.ndarray:
    """∫ rate dt at the end of each step (rectangle rule, as the simulation integrates)."""
    return np.cumsum(np.asarray(rate, dtype=float)) * dt_s


def bilinear(x_grid, y_grid, table, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``table[x, y]`` on the points ``x`` × ``y``, interpolated as the simulation does."""
    along_y = np.array([np.interp(y, y_grid, row) for row in np.asarray(table)])
    return np.array([np.interp(x, x_grid, column) for column in along_y.T]).T


def brake_efficiency_map(maps, lhv_j_per_g: float, subdivisions: int = 8):
    """(speed rpm, torque N·m, η %) over the fuel map, each cell split ``subdivisions`` times.

    η = T·ω / (ṁ·LHV), masked where torque ≤ 0, where no fuel flows and above full load.
    """
    speed_knots, torque_knots = maps.fuel_speed_rad_s[KNOTS], maps.fuel_torque_nm[KNOTS]
    fine = [np.interp(np.linspace(0, g.size - 1, subdivisions * (g.size - 1) + 1), np.arange(g.size), g)
            for g in (speed_knots, torque_knots)]
    fuel_w = lhv_j_per_g * bilinear(speed_knots, torque_knots, maps.fuel_rate_g_s, *fine)
    speed, torque = np.meshgrid(*fine, indexing="ij")
    full_load = np.interp(speed, maps.engine_speed_rad_s[KNOTS], maps.engine_full_load_nm)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = 100.0 * torque * speed / fuel_w
    hidden = (torque <= 0.0) | (fuel_w <= 0.0) | (torque > full_load + 1e-9) | ~np.isfinite(eta)
    return speed / RAD_S_PER_RPM, torque, np.ma.masked_where(hidden, eta)


def default_title(summary) -> str:
    if summary.fuel_g > 0.0:
        economy = f"{summary.mpg_us:.1f} mpg (US), {summary.fuel_l_per_100km:.2f} L/100 km"
        net_kwh = summary.battery_net_energy_j / J_PER_KWH
        if abs(net_kwh) >= 0.0005:  # a raw figure: the battery did not end where it began
            economy += f" raw, battery {abs(net_kwh):.3f} kWh {'out' if net_kwh > 0.0 else 'in'}"
    else:
        economy = f"{summary.battery_net_kwh_per_100km:.2f} kWh/100 km at the battery"
    driven = f" driven by {summary.strategy}" if summary.optimum else ""  # an optimiser, not the car's own rules
    return f"{summary.vehicle_name} on {summary.cycle.upper()}{driven}: {economy}, time step {summary.dt_s:g} s"


def speed_panel(ax, t: np.ndarray, trace, dt_s: float) -> None:
    """Speed against the desired speed, with the EPA ±2 mph / ±1 s band."""
    low, high = epa_band(trace["speed_desired_mps"].to_numpy(), dt_s)
    ax.fill_between(t, low / MPS_PER_KMH, high / MPS_PER_KMH, color=ORANGE, alpha=0.35, lw=0,
                    label="EPA band (±2 mph, ±1 s)")
    ax.plot(t, trace["speed_desired_mps"] / MPS_PER_KMH, color="black", lw=1.0, ls="--", label="desired")
    ax.plot(t, trace["speed_mps"] / MPS_PER_KMH, color=BLUE, lw=1.2, label="vehicle")
    speed = trace["speed_mps"].to_numpy()
    outside = (speed < low - 1e-9) | (speed > high + 1e-9)
    if outside.any():
        ax.plot(t, np.where(outside, speed, np.nan) / MPS_PER_KMH, color=VERMILLION, lw=3.0,
                label=f"outside band ({outside.sum() * dt_s:.1f} s)")
    ax.set_ylabel("speed (km/h)")
    ax.set_ylim(bottom=0.0)
    ax.legend(**SIDE_LEGEND)


def soc_window(spec) -> tuple[float, float]:
    """The SOC window the vehicle keeps to: its strategy's, or its traction battery's."""
    control = getattr(spec, "control", None)
    if hasattr(control, "soc_low"):
        return control.soc_low, control.soc_high
    return spec.battery.soc_min, spec.battery.soc_max


def window_name(spec) -> str:
    """What ``soc_window`` is to the car: a plug-in's strategy keeps SOC in its charge-sustaining
    band only once it has run its battery down to it."""
    plug_in = getattr(spec, "charger", None) is not None and hasattr(getattr(spec, "control", None), "soc_low")
    return "charge-sustaining band" if plug_in else "SOC window"


def soc_panel(ax, t: np.ndarray, trace, dt_s: float, spec) -> None:
    """State of charge with its window; the engine temperature on a twin axis if traced."""
    soc = 100.0 * trace["soc"].to_numpy()
    low, high = (100.0 * level for level in soc_window(spec))
    # Show the whole window unless the SOC barely moves in it; then zoom on the SOC.
    zoom = np.ptp(soc) < 0.1 * (high - low)
    lo, hi = (soc.min(), soc.max()) if zoom else (min(soc.min(), low), max(soc.max(), high))
    pad = max(0.08 * (hi - lo), 0.25)
    ax.set_ylim(lo - pad, hi + pad)
    ax.plot(t, soc, color=GREEN, lw=1.4, label="SOC")
    off_scale = [f"{level:.0f} %" for level in (low, high) if not lo - pad <= level <= hi + pad]
    label = f"{window_name(spec)} {low:.0f}–{high:.0f} %"
    if off_scale:  # name the one off scale, if only one
        label += f" ({off_scale[0]} off scale)" if len(off_scale) == 1 else " (off scale)"
    for level in (low, high):
        ax.axhline(level, color="dimgray", ls="--", lw=1.0, label=label if level == low else None)
    ax.set_ylabel("SOC (%)")
    legend_with_temperature(ax, t, trace)


def legend_with_temperature(ax, t: np.ndarray, trace) -> None:
    """The panel's legend, with the engine temperature on a twin axis if traced (``temperature_twin``)."""
    handles, labels = ax.get_legend_handles_labels()
    twin = temperature_twin(ax, t, trace)
    if twin is not None:
        more_handles, more_labels = twin.get_legend_handles_labels()
        handles, labels = handles + more_handles, labels + more_labels
    ax.legend(handles, labels, **{**SIDE_LEGEND, "bbox_to_anchor": (1.09 if twin is not None else 1.01, 1.0)})


def temperature_twin(ax, t: np.ndarray, trace):
    """The engine temperature on a twin axis, if the trace has it (all zero or NaN: no thermal model)."""
    if "engine_temperature_c" not in trace.columns:
        return None
    temperature = trace["engine_temperature_c"].to_numpy()
    if not np.isfinite(temperature).any() or np.nanmax(np.abs(temperature)) == 0.0:
        return None
    twin = ax.twinx()
    twin.plot(t, temperature, color=PURPLE, lw=1.2, label="engine temperature")
    low, high = np.nanmin(temperature), np.nanmax(temperature)
    half = max(0.55 * (high - low), 5.0)  # at least ±5 K, so a warm engine's wiggles stay small
    twin.set_ylim(0.5 * (low + high) - half, 0.5 * (low + high) + half)
    twin.set_ylabel("engine temperature (°C)", color=PURPLE)
    twin.tick_params(axis="y", colors=PURPLE)
    return twin


def fuel_panel(ax, t: np.ndarray, trace, dt_s: float, with_temperature: bool = False) -> None:
    """Cumulative fuel, g; the engine temperature on a twin axis where no SOC panel carries it."""
    ax.plot(t, cumulative(trace["fuel_rate_g_s"].to_numpy(), dt_s), color=VERMILLION, lw=1.4, label="fuel used")
    ax.set_ylabel("fuel (g)")
    ax.set_ylim(bottom=0.0)
    if with_temperature:
        legend_with_temperature(ax, t, trace)
    else:
        ax.legend(**SIDE_LEGEND)


def battery_flows_kwh(trace, dt_s: float) -> dict[str, np.ndarray]:
    """Cumulative battery energy at its terminals, kWh, split as the summary splits it: out
    (``energy_consumed_j``: assist plus accessories), in from braking (``energy_regen_braking_j``)
    and in otherwise (``energy_charge_engine_j``). From the trace's split of the terminal power
    by sign, made piece by piece, so the curves end at the summary's totals at any step."""
    def kwh(column: str) -> np.ndarray:
        return cumulative(trace[column].to_numpy(), dt_s) / J_PER_KWH

    out, into = kwh("battery_terminal_out_w"), kwh("battery_terminal_in_w")
    regen = kwh("regen_to_battery_w" if "regen_to_battery_w" in trace.columns else "battery_in_braking_w")
    return {"consumed": out, "regen": regen, "charge": into - regen, "net": out - into}


def battery_panel(ax, t: np.ndarray, trace, dt_s: float, summary) -> None:
    """Cumulative battery energy at the terminals, kWh, in the summary's terms, each labelled with
    the summary's own total."""
    flows = battery_flows_kwh(trace, dt_s)
    lines = [("consumed", "consumed (assist + accessories)", summary.energy_consumed_j, VERMILLION),
             ("regen", "regenerated by braking", summary.energy_regen_braking_j, GREEN)]
    if summary.energy_charge_engine_j > 0.0 or summary.fuel_g > 0.0:
        lines.append(("charge", "charged by the engine", summary.energy_charge_engine_j, PURPLE))
    for key, label, total_j, colour in lines:
        ax.plot(t, flows[key], color=colour, lw=1.4, label=f"{label}: {total_j / J_PER_KWH:.4f} kWh")
    ax.plot(t, flows["net"], color="dimgray", lw=1.0, ls="--",
            label=f"net out: {summary.battery_net_energy_j / J_PER_KWH:.4f} kWh")
    ax.axhline(0.0, color="gray", lw=0.6)
    ax.set_ylabel("battery, terminals (kWh)")
    ax.legend(**SIDE_LEGEND)


def mode_panel(ax, t: np.ndarray, trace, dt_s: float) -> None:
    """One coloured band per step, by mode."""
    modes = list(trace["mode"].cat.categories)
    styles = [MODE_STYLE.get(m, (m.replace("_", " "), "#777777")) for m in modes]
    cmap = ListedColormap([colour for _, colour in styles])
    norm = BoundaryNorm(np.arange(len(modes) + 1) - 0.5, len(modes))
    edges = np.append(t, t[-1] + dt_s)
    ax.pcolormesh(edges, [0.0, 1.0], trace["mode"].cat.codes.to_numpy()[None, :], cmap=cmap, norm=norm,
                  shading="flat")
    ax.set_yticks([])
    ax.set_ylabel("mode")
    ax.set_xlabel("time (s)")
    handles = [Patch(color=colour, label=name) for name, colour in styles]
    ax.legend(handles=handles, **{**SIDE_LEGEND, "bbox_to_anchor": (1.01, 1.6), "ncol": 2})


def engine_panel(fig, ax, trace, vehicle) -> None:
    """Fired operating points over the brake-efficiency map and the full-load curve."""
    maps = vehicle.maps
    rpm, torque, eta = brake_efficiency_map(maps, vehicle.spec.engine.fuel_lhv_j_per_g)
    top = 5.0 * np.ceil(eta.max() / 5.0)
    filled = ax.contourf(rpm, torque, eta, levels=np.arange(0.0, top + 0.1, 2.5), cmap="cividis", alpha=0.6)
    lines = ax.contour(rpm, torque, eta, levels=[lv for lv in (10, 20, 25, 30, 33, 36, 38) if lv < eta.max()],
                       colors="black", linewidths=0.6, alpha=0.8)
    ax.clabel(lines, fmt="%g %%", fontsize=8)
    bar = fig.colorbar(filled, cax=ax.inset_axes([1.01, 0.0, 0.02, 1.0]), ticks=np.arange(0.0, top + 0.1, 5.0))
    bar.set_label("brake efficiency (%)")
    full_rpm = maps.engine_speed_rad_s[KNOTS] / RAD_S_PER_RPM
    full_nm = np.asarray(maps.engine_full_load_nm)
    ceiling = 1.08 * max(full_nm.max(), torque.max())
    ax.plot(full_rpm, full_nm, color="black", lw=2.0, zorder=3, label="full load")
    fired = fired_points(trace, maps)
    ax.scatter(trace["engine_speed_rad_s"].to_numpy()[fired] / RAD_S_PER_RPM,
               trace["engine_torque_nm"].to_numpy()[fired], s=6, color=VERMILLION, edgecolors="none",
               alpha=0.5, zorder=4, label=f"operating points, fuel on ({fired.sum()} steps)")
    ax.set_xlim(full_rpm.min() * 0.95, full_rpm.max() * 1.02)
    ax.set_ylim(min(0.0, ax.get_ylim()[0]), ceiling)
    ax.set_xlabel("engine speed (rpm)")
    ax.set_ylabel("engine torque (N·m)")
    ax.set_title("engine operating points on the brake-efficiency map", fontsize=10, loc="left")
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, fontsize=9, frameon=False)


def fired_points(trace, maps) -> np.ndarray:
    """The rows whose engine point (its longest piece's speed and torque) is fired: fuel in the
    step, and the piece's torque above the closed-throttle curve, where a fuel cut holds it. A
    row's fuel is the mean over the step's pieces, so a cut piece beside a fired one had been
    drawn as fired, at the closed-throttle torque."""
    speed, torque = trace["engine_speed_rad_s"].to_numpy(), trace["engine_torque_nm"].to_numpy()
    closed = np.interp(speed, maps.engine_speed_rad_s[KNOTS], maps.engine_closed_throttle_nm)
    return (trace["fuel_rate_g_s"].to_numpy() > 0.0) & (speed > 0.0) & (torque > closed + 1e-9 * np.abs(closed))


def engine_on_map(trace, vehicle) -> bool:
    """Whether the vehicle's engine has a fuel map to show its points on (an engine given only as
    an efficiency against power, as FASTSim's records give it, has none: its map slots are
    placeholders)."""
    maps = vehicle.maps
    return (hasattr(maps, "fuel_rate_g_s") and np.ptp(maps.fuel_rate_g_s) > 0.0
            and np.isfinite(trace["engine_speed_rad_s"]).any())


MACHINES = {"motor": "motor", "machine": "machine", "generator": "generator (MG1)"}  # Maps prefix -> label


def machines_on_maps(trace, vehicle) -> list[str]:
    """The Maps prefixes of the electric machines with an efficiency map and a torque in the trace
    (a machine given only as a power curve has no map to show)."""
    maps = vehicle.maps
    return [prefix for prefix in MACHINES if f"{prefix}_torque_nm" in trace.columns
            and hasattr(maps, f"{prefix}_efficiency") and np.ptp(getattr(maps, f"{prefix}_efficiency")) > 0.0]


def machine_panel(fig, ax, trace, vehicle, prefix: str) -> None:
    """A machine's operating points over its efficiency map (scaled as the simulation reads it:
    at the same fraction of its torque) and its torque curve, motoring and generating."""
    maps, declaration = vehicle.maps, TOPOLOGIES[vehicle.kind].DECLARATION
    scale_name = f"{prefix}_torque_scale"
    scale = vehicle.parameters[declaration.P[scale_name.upper()]] if scale_name in declaration.parameters else 1.0
    speed_grid, torque_grid = getattr(maps, f"{prefix}_speed_rad_s")[KNOTS], getattr(maps, f"{prefix}_torque_nm")[KNOTS]
    speed, torque = np.meshgrid(speed_grid / RAD_S_PER_RPM, scale * torque_grid, indexing="ij")
    eta = 100.0 * np.asarray(getattr(maps, f"{prefix}_efficiency"))
    filled = ax.contourf(speed, torque, eta, levels=np.arange(50.0, 100.1, 2.5), cmap="cividis", alpha=0.6,
                         extend="min")
    bar = fig.colorbar(filled, cax=ax.inset_axes([1.01, 0.0, 0.02, 1.0]), ticks=np.arange(50.0, 100.1, 10.0))
    bar.set_label("efficiency (%)")
    limit_rpm = getattr(maps, f"{prefix}_limit_speed_rad_s")[KNOTS] / RAD_S_PER_RPM
    limit_nm = scale * np.asarray(getattr(maps, f"{prefix}_max_torque_nm"))
    ax.plot(limit_rpm, limit_nm, color="black", lw=2.0, zorder=3, label="torque curve")
    ax.plot(limit_rpm, -limit_nm, color="black", lw=2.0, zorder=3)
    speed_column = f"{prefix}_speed_rad_s" if f"{prefix}_speed_rad_s" in trace.columns else "engine_speed_rad_s"
    working = trace[f"{prefix}_torque_nm"].to_numpy() != 0.0
    ax.scatter(np.abs(trace[speed_column].to_numpy()[working]) / RAD_S_PER_RPM,
               trace[f"{prefix}_torque_nm"].to_numpy()[working], s=6, color=VERMILLION, edgecolors="none",
               alpha=0.5, zorder=4, label=f"operating points ({working.sum()} steps)")
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set_xlim(0.0, limit_rpm.max() * 1.02)
    ax.set_xlabel(f"{MACHINES[prefix]} speed (rpm)")
    ax.set_ylabel("torque (N·m)")
    ax.set_title(f"{MACHINES[prefix]} operating points on its efficiency map", fontsize=10, loc="left")
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, fontsize=9, frameon=False)


def panels_of(trace, vehicle, summary=None) -> list[tuple[object, float]]:
    """(draw, relative height) of the time panels the powertrain has: no SOC or battery energy
    without a traction battery, no fuel without an engine."""
    has_battery, has_engine = "soc" in trace.columns, getattr(vehicle.spec, "engine", None) is not None
    panels = [(speed_panel, 2.4), (partial(soc_panel, spec=vehicle.spec), 1.5) if has_battery else None,
              (partial(fuel_panel, with_temperature=not has_battery), 1.2) if has_engine else None,
              (partial(battery_panel, summary=summary), 1.4) if has_battery else None,
              (mode_panel, 0.45)]
    return [panel for panel in panels if panel is not None]


def plot_run(result: Result, vehicle, path, title: str | None = None) -> Path:
    """Write a one-page PNG of ``result`` (a run of ``vehicle`` with its trace) to ``path``."""
    trace = getattr(result, "trace", None)
    if trace is None or len(trace) == 0:
        raise ValueError("plot_run needs a result with a trace: run simulate(..., trace=True)")
    path = Path(path)
    dt_s = trace_dt(trace, result.summary.dt_s)
    t = trace["time_s"].to_numpy()
    panels = panels_of(trace, vehicle, result.summary)
    maps_drawn = (["engine"] if engine_on_map(trace, vehicle) else []) + machines_on_maps(trace, vehicle)
    heights = [height for _, height in panels] + [0.12, *[3.2] * len(maps_drawn)] * bool(maps_drawn)
    fig = Figure(figsize=(12, 1.0 + 1.35 * sum(heights)), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(len(heights), 1, height_ratios=heights)
    axes = [fig.add_subplot(grid[0])]
    axes += [fig.add_subplot(grid[i], sharex=axes[0]) for i in range(1, len(panels))]
    for ax, (draw, _) in zip(axes, panels):
        draw(ax, t, trace, dt_s)
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
        ax.grid(alpha=0.3)
    axes[0].set_xlim(t[0], t[-1] + dt_s)
    for row, drawn in enumerate(maps_drawn, start=len(panels) + 1):  # after a spacer row
        ax = fig.add_subplot(grid[row])
        if drawn == "engine":
            engine_panel(fig, ax, trace, vehicle)  # an engine on its fuel map
        else:
            machine_panel(fig, ax, trace, vehicle, drawn)
    headline = default_title(result.summary)
    fig.suptitle(headline if title is None else f"{title}\n{headline}", fontsize=13)
    fig.savefig(path, dpi=110)
    return path
