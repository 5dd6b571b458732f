"""
The envelope maps of a sweep: one figure per grid of the spec.

A grid over two parameters is drawn as a map of cells, speed ratio across when it is one of
them: on the left the outcome of each case, coloured by what ended it (the plant's check
that fired) or green where the biped followed, with the sim time of the failure written in
the cell; on the right the smallest margin of each check over the case (torque, friction,
normal force, theta rate), blue where it stayed inside its limit and red where it crossed,
on a scale centred on the limit (white).
The spec's reference point (by default the steering scenario's leader) is marked with a
star. A Latin hypercube is drawn as points over its first two parameters.
"""
from __future__ import annotations

from pathlib import Path

from biped_bringup.sweep.case import outcome_class
from biped_bringup.sweep.spec import PARAMETERS
import numpy as np

#: Outcome classes in legend order, with their colours.
CLASS_COLOURS = {
    "followed": "#2ca02c",
    "not following": "#bcbd22",
    "theta_stalled": "#1f77b4",
    "torque_limit": "#d62728",
    "friction_cone": "#ff7f0e",
    "normal_force": "#9467bd",
    "impact_impulse": "#8c564b",
    "no_liftoff": "#e377c2",
    "fall": "#17becf",
    "ground_penetration": "#7f7f7f",
    "worker_died": "#000000",
}
CRASHED_COLOUR = "#444444"
#: The diverging colour map of the margins: red past the limit, white at it, blue inside.
MARGIN_COLOURS = "RdBu"

#: The margins drawn, with their titles and units.
MARGINS = (
    ("min_torque_margin", "torque: limit - |torque| [N m]"),
    ("min_friction_margin", "friction: mu F_z - |F_xy| [N]"),
    ("min_normal_force", "normal ground force F_z [N]"),
    ("min_theta_rate", "step progress -dtheta/dt [rad/s]"),
)


def _colour(name: str) -> str:
    return CLASS_COLOURS.get(name, CRASHED_COLOUR)


def axis_label(spec, name: str) -> str:
    """Return the label of case parameter ``name``'s axis, with its unit."""
    p = PARAMETERS[name]
    if name == "speed_ratio":
        return f"leader's final speed / gait's {spec.gait_speed:.3f} m/s"
    return f"{name} [{p.unit}]" if p.unit != "-" else name


def _position(values: list, value: float) -> float | None:
    """
    Return where ``value`` falls on a categorical axis of ``values`` (sorted).

    Interpolated between cells; None outside them.
    """
    if not values[0] <= value <= values[-1]:
        return None
    return float(np.interp(value, values, np.arange(len(values))))


def margin_norm(values: np.ndarray):
    """
    Return the colour scale of a margin map: linear, centred on zero margin.

    Zero (the limit) is the middle of the diverging map, a violation is on the red side and
    a margin on the blue side, and equal distances from the limit get equally strong
    colours on both sides, whatever values the map holds: a map whose cells are all past
    their limit is all red, its least violated cell the palest.
    """
    from matplotlib.colors import CenteredNorm

    finite = np.abs(values[np.isfinite(values)])
    reach = float(finite.max()) if finite.size else 0.0
    return CenteredNorm(vcenter=0.0, halfrange=reach if reach > 0.0 else 1.0)


def _grid_figure(spec, grid, rows_by_id: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch
    import matplotlib.pyplot as plt

    axes = list(grid.axes)
    if "speed_ratio" in axes:
        axes.remove("speed_ratio")
        axes.insert(0, "speed_ratio")
    x_name = axes[0]
    y_name = axes[1] if len(axes) > 1 else None
    cases = [spec.by_id[i] for i in grid.case_ids]
    xs = sorted({c.parameters[x_name] for c in cases})
    ys = sorted({c.parameters[y_name] for c in cases}) if y_name else [0.0]
    cell = {}
    for case in cases:
        key = (xs.index(case.parameters[x_name]),
               ys.index(case.parameters[y_name]) if y_name else 0)
        cell[key] = rows_by_id.get(case.case_id)
    classes = [name for name in CLASS_COLOURS
               if any(r is not None and outcome_class(r) == name for r in cell.values())]
    classes += sorted({outcome_class(r) for r in cell.values() if r is not None} - set(classes))
    codes = np.full((len(ys), len(xs)), np.nan)
    for (i, j), row in cell.items():
        if row is not None:
            codes[j, i] = classes.index(outcome_class(row))

    figure = plt.figure(figsize=(16, 7.2), constrained_layout=True)
    layout = figure.add_gridspec(2, 4, width_ratios=[1.6, 1.6, 1, 1])
    ax = figure.add_subplot(layout[:, :2])
    cmap = ListedColormap([_colour(name) for name in classes] or ["white"])
    ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5,
                  np.ma.masked_invalid(codes), cmap=cmap, vmin=-0.5,
                  vmax=max(len(classes), 1) - 0.5, edgecolors="white", linewidth=1.0)
    for (i, j), row in cell.items():
        if row is None:
            ax.text(i, j, "not run", ha="center", va="center", fontsize=7, color="grey")
        elif row["outcome"] == "failed":
            ax.text(i, j, f"{row['failure_time']:.1f} s", ha="center", va="center",
                    fontsize=7, color="white")
    handles = [Patch(color=_colour(name), label=name) for name in classes]

    def ticks(a):
        a.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
        a.set_yticks(range(len(ys)), [f"{v:g}" for v in ys] if y_name else [""])
        a.set_xlim(-0.5, len(xs) - 0.5)
        a.set_ylim(-0.5, len(ys) - 0.5)

    reference = spec.reference
    mark = None
    if reference is not None:
        px = _position(xs, reference[x_name])
        py = _position(ys, reference[y_name]) if y_name else 0.0
        if px is not None and py is not None:
            mark = (px, py)
    if mark is not None:
        ax.plot(*mark, marker="*", markersize=20, color="gold", markeredgecolor="black")
        handles.append(plt.Line2D([], [], marker="*", markersize=14, color="gold",
                                  markeredgecolor="black", linestyle="",
                                  label=reference["label"]))
    ticks(ax)
    ax.set_xlabel(axis_label(spec, x_name))
    ax.set_ylabel(axis_label(spec, y_name) if y_name else "")
    # The leader's parameters that hold across the map (the speed schedule is in the spec).
    first = cases[0].parameters
    fixed = {k: first[k] for k in ("turn_angle", "turn_radius", "stiffness", "damping",
                                   "push_x", "push_y", "push_rise") if k not in grid.axes}
    if fixed.get("turn_angle") == 0.0:
        fixed.pop("turn_radius")
    if fixed.get("push_rise") == 0.0:
        fixed.pop("push_rise")
    # The robot's departures from its model, where the map has any.
    fixed.update({k: first[k] for k in ("velocity_noise", "impact_velocity_noise",
                                        "mass_error", "random_seed")
                  if k not in grid.axes and first[k] != 0.0})
    ax.set_title(f"{spec.name} / {grid.name}: outcome (failure time in the cell)\n"
                 + ", ".join(f"{k} {v:g}" + ("" if PARAMETERS[k].unit == "-" else
                                             f" {PARAMETERS[k].unit}")
                             for k, v in fixed.items()),
                 fontsize=10)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.09), ncol=5,
              fontsize=8, frameon=False)

    for k, (column, title) in enumerate(MARGINS):
        a = figure.add_subplot(layout[k // 2, 2 + k % 2])
        values = np.full((len(ys), len(xs)), np.nan)
        for (i, j), row in cell.items():
            if row is not None:
                values[j, i] = row[column]
        mesh = a.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5,
                            np.ma.masked_invalid(values), cmap=MARGIN_COLOURS,
                            norm=margin_norm(values), edgecolors="white", linewidth=0.5)
        figure.colorbar(mesh, ax=a, shrink=0.9)
        if mark is not None:
            a.plot(*mark, marker="*", markersize=12, color="gold", markeredgecolor="black")
        ticks(a)
        a.tick_params(labelsize=7)
        a.set_title(f"smallest {title}", fontsize=9)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def _scatter_figure(spec, grid, rows_by_id: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = list(grid.axes)
    if "speed_ratio" in axes:
        axes.remove("speed_ratio")
        axes.insert(0, "speed_ratio")
    x_name, y_name = axes[0], (axes[1] if len(axes) > 1 else None)
    rows = [rows_by_id[i] for i in grid.case_ids if i in rows_by_id]
    figure, (ax, ax_margin) = plt.subplots(1, 2, figsize=(13, 5.5), constrained_layout=True)
    for name in dict.fromkeys(outcome_class(r) for r in rows):
        chosen = [r for r in rows if outcome_class(r) == name]
        ax.scatter([r[x_name] for r in chosen],
                   [r[y_name] if y_name else 0.0 for r in chosen], s=30,
                   color=_colour(name), label=name, edgecolors="black", linewidths=0.3)
    torque = np.array([r["min_torque_margin"] for r in rows])
    points = ax_margin.scatter([r[x_name] for r in rows],
                               [r[y_name] if y_name else 0.0 for r in rows], s=30,
                               c=torque, cmap=MARGIN_COLOURS, norm=margin_norm(torque),
                               edgecolors="black", linewidths=0.3)
    figure.colorbar(points, ax=ax_margin, label="smallest torque margin [N m]")
    reference = spec.reference
    for a in (ax, ax_margin):
        if reference is not None:
            a.plot(reference[x_name], reference[y_name] if y_name else 0.0, marker="*",
                   markersize=16, color="gold", markeredgecolor="black", linestyle="",
                   label=reference["label"] if a is ax else None)
        a.set_xlabel(axis_label(spec, x_name))
        a.set_ylabel(axis_label(spec, y_name) if y_name else "")
    ax.legend(fontsize=8)
    ax.set_title(f"{spec.name} / {grid.name}: outcome of {len(rows)} sampled cases",
                 fontsize=10)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def make_sweep_figures(spec, rows: list, out: str | Path) -> list:
    """Write ``figures/envelope_<grid>.png`` for each grid; return the paths."""
    folder = Path(out) / "figures"
    folder.mkdir(parents=True, exist_ok=True)
    rows_by_id = {row["case_id"]: row for row in rows}
    paths = []
    for grid in spec.grids:
        path = folder / f"envelope_{grid.name}.png"
        if grid.kind == "grid" and len(grid.axes) <= 2:
            paths.append(_grid_figure(spec, grid, rows_by_id, path))
        elif len(grid.axes) >= 1:
            paths.append(_scatter_figure(spec, grid, rows_by_id, path))
    return paths
