"""
Two envelopes over one spec, overlaid: where each of two controllers follows its leader.

Each is a sweep's results directory (``biped sweep --gait A --out DIR``) of the same spec;
their cases are matched by the leader's parameters (the case ids differ, as they digest
the gait). For every grid of up to two axes, one map: each cell coloured by which of the two
followed (both, only the first, only the second, neither) and split in two halves that name
what ended each walk.
"""
from __future__ import annotations

from pathlib import Path

from biped_bringup.sweep.case import outcome_class
from biped_bringup.sweep.figures import axis_label
from biped_bringup.sweep.run import read_results, SweepError
from biped_bringup.sweep.spec import load_spec, PARAMETERS
import numpy as np

#: Overlay classes, in legend order, with their colours.
OVERLAY_COLOURS = {"both": "#2ca02c", "only {second}": "#1f77b4",
                   "only {first}": "#ff7f0e", "neither": "#bbbbbb"}
#: What ended a walk, abbreviated in its half cell.
SHORT = {"followed": "ok", "not following": "off", "theta_stalled": "stall",
         "torque_limit": "torque", "friction_cone": "slip", "normal_force": "lift",
         "impact_impulse": "impulse", "no_liftoff": "no lift", "fall": "fall"}


def _key(row_or_parameters: dict) -> tuple:
    return tuple(round(float(row_or_parameters[name]), 9) for name in PARAMETERS)


def load_pair(first: str | Path, second: str | Path):
    """Return (spec, rows of the first, rows of the second) keyed by the leader's parameters."""
    specs = [Path(folder) / "spec.yaml" for folder in (first, second)]
    for path in specs:
        if not path.exists():
            raise SweepError(f"{path.parent}: no spec.yaml (not a sweep's results directory)")
    if specs[0].read_bytes() != specs[1].read_bytes():
        raise SweepError(f"{first} and {second} were swept from different specs")
    spec = load_spec(specs[0])
    return spec, *({_key(row): row for row in read_results(folder)}
                   for folder in (first, second))


def compare_figures(first: str | Path, second: str | Path, names: tuple[str, str],
                    out: str | Path) -> list:
    """Write ``<out>/overlay_<grid>.png`` for each grid of up to two axes; return the paths."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch
    import matplotlib.pyplot as plt

    spec, rows_a, rows_b = load_pair(first, second)
    labels = [label.format(first=names[0], second=names[1]) for label in OVERLAY_COLOURS]
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for grid in spec.grids:
        if grid.kind != "grid" or len(grid.axes) > 2:
            continue
        axes = list(grid.axes)
        if "speed_ratio" in axes:
            axes.remove("speed_ratio")
            axes.insert(0, "speed_ratio")
        x_name, y_name = axes[0], (axes[1] if len(axes) > 1 else None)
        cases = [spec.by_id[i] for i in grid.case_ids]
        xs = sorted({c.parameters[x_name] for c in cases})
        ys = sorted({c.parameters[y_name] for c in cases}) if y_name else [0.0]
        codes = np.full((len(ys), len(xs)), np.nan)
        texts = []
        for case in cases:
            i = xs.index(case.parameters[x_name])
            j = ys.index(case.parameters[y_name]) if y_name else 0
            a, b = rows_a.get(_key(case.parameters)), rows_b.get(_key(case.parameters))
            if a is None or b is None:
                texts.append((i, j, "not run", "not run"))
                continue
            followed = (bool(a["followed"]), bool(b["followed"]))
            codes[j, i] = {(True, True): 0, (False, True): 1, (True, False): 2,
                           (False, False): 3}[followed]
            texts.append((i, j, *(SHORT.get(outcome_class(r), outcome_class(r))
                                  for r in (a, b))))
        figure, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(xs) + 2.5),
                                           max(3.0, 0.8 * len(ys) + 2.2)),
                                  constrained_layout=True)
        ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5,
                      np.ma.masked_invalid(codes), cmap=ListedColormap(
                          list(OVERLAY_COLOURS.values())), vmin=-0.5, vmax=3.5,
                      edgecolors="white", linewidth=1.0)
        for i, j, text_a, text_b in texts:
            ax.text(i, j + 0.18, text_a, ha="center", va="center", fontsize=7)
            ax.text(i, j - 0.18, text_b, ha="center", va="center", fontsize=7,
                    fontweight="bold")
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys] if y_name else [""])
        ax.set_xlabel(axis_label(spec, x_name))
        ax.set_ylabel(axis_label(spec, y_name) if y_name else "")
        ax.set_title(f"{spec.name} / {grid.name}\nupper: {names[0]}; lower, bold: {names[1]}",
                     fontsize=10)
        ax.legend(handles=[Patch(color=colour, label=label) for label, colour in
                           zip(labels, OVERLAY_COLOURS.values())],
                  loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
        path = folder / f"overlay_{grid.name}.png"
        figure.savefig(path, dpi=110)
        plt.close(figure)
        paths.append(path)
    return paths


def followed_counts(first: str | Path, second: str | Path) -> dict:
    """Return, per grid, how many cases each followed and how many it holds."""
    spec, rows_a, rows_b = load_pair(first, second)
    counts = {}
    for grid in spec.grids:
        keys = [_key(spec.by_id[i].parameters) for i in grid.case_ids]
        counts[grid.name] = tuple(sum(bool(rows[k]["followed"]) for k in keys if k in rows)
                                  for rows in (rows_a, rows_b)) + (len(keys),)
    return counts
