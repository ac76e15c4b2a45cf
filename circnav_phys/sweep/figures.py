"""Figures of a sweep: the basin plot (success rate against each varied level, with 95 %
Wilson intervals, inside and outside the admissible set) and a heatmap of the first two
level axes, each axis labelled with its unit. matplotlib is imported lazily with the Agg
backend."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .stats import rate

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .spec import LoadedSweep

__all__ = ["axis_label", "basin_figure", "heatmap_figure", "save_sweep_figures"]

#: Units of the values a sweep can vary, by the last part of the path (docs/scenario.md);
#: a path not listed (gains, counts, names) is drawn without one rather than a guessed one.
_UNITS = {
    "perturb_position.sd": "m", "perturb_heading.sd": "rad", "perturb_heading.offset": "rad",
    "position": "m", "target": "m", "safety_radius": "m", "radius": "m", "range": "m",
    "sensor_range": "m", "speed": "m/s", "heading": "rad", "turn_rate": "rad/s",
    "max_turn_rate": "rad/s", "leader": "rad/s", "follower": "rad/s", "duration": "s",
    "dt": "s", "period": "s", "bearing_noise": "rad", "alpha_noise": "rad", "e1_bar": "rad",
    "e2_bar": "rad", "eta": "rad", "max_force": "N",
    # issue 15: delays, actuation, the target's motion, obstacles
    "delay": "s", "communication_delay": "s", "turn_lag": "s", "angular_speed": "rad/s",
    "phase": "rad", "start": "m", "points": "m", "times": "s", "centre": "m",
    "thickness": "m",
}


def axis_label(name: str) -> str:
    """A level axis's name with its unit: ``perturb_position.sd (m)``."""
    unit = _UNITS.get(name)
    if unit is None:
        last = name.rsplit(".", 1)[-1].split("[", 1)[0]
        unit = _UNITS.get(last)
    return f"{name} ({unit})" if unit else name


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def basin_figure(sweep: LoadedSweep, rows: Sequence[Mapping[str, Any]]) -> Figure:
    """One panel per level axis: success rate against the level, marginal over the other
    axes, for all runs and split by whether the start was inside the admissible set."""
    plt = _plt()
    axes = sweep.axes
    fig, panels = plt.subplots(1, max(1, len(axes)), figsize=(4.6 * max(1, len(axes)), 3.8),
                               squeeze=False)
    for ax, axis in zip(panels[0], axes, strict=False):
        col = f"param:{axis.name}"
        numeric = all(isinstance(v, int | float) and not isinstance(v, bool)
                      for v in axis.values)
        xs = list(axis.values) if numeric else list(range(len(axis.values)))
        series = (("all runs", None, "k", "o"), ("inside admissible set", True, "tab:green", "s"),
                  ("outside", False, "tab:red", "^"))
        for n, (label, adm, color, marker) in enumerate(series):
            px, py, lo, hi = [], [], [], []
            for x, v in zip(xs, axis.values, strict=True):
                sel = [r for r in rows if r.get(col) == v
                       and (adm is None or r.get("admissible") is adm)]
                stats = rate(sel)
                if stats["n"] == 0:
                    continue
                px.append(x)
                py.append(stats["rate"])
                lo.append(max(0.0, stats["rate"] - stats["ci95"][0]))  # rounding at 0, 1
                hi.append(max(0.0, stats["ci95"][1] - stats["rate"]))
            if not px:
                continue
            shift = (n - 1) * 0.012 * (max(xs) - min(xs) if len(xs) > 1 else 1.0)
            ax.errorbar([x + shift for x in px], py, yerr=[lo, hi], color=color, marker=marker,
                        capsize=3, lw=1.2 if adm is None else 0.8,
                        ls="-" if adm is None else "--", label=label)
        if not numeric:
            ax.set_xticks(xs, [str(v) for v in axis.values])
        ax.set_xlabel(axis_label(axis.name))
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    panels[0][0].set_ylabel("P(converging), 95 % Wilson CI")
    if panels[0][0].get_legend_handles_labels()[0]:
        panels[0][0].legend(fontsize=8, loc="lower left")
    else:  # no sample ran (every one invalid or an error): say so, not an empty key
        panels[0][0].text(0.5, 0.5, "no sample ran to an outcome\n(see the table's message"
                          " column)", transform=panels[0][0].transAxes, ha="center",
                          va="center", fontsize=9, parse_math=False)
    fig.suptitle(f"{Path(sweep.source).name}: {len(rows)} samples", fontsize=10)
    fig.tight_layout()
    return fig


def heatmap_figure(sweep: LoadedSweep, rows: Sequence[Mapping[str, Any]]) -> Figure:
    """Success rate over the first two level axes (marginal over any others)."""
    import numpy as np

    plt = _plt()
    a, b = sweep.axes[0], sweep.axes[1]
    grid = np.full((len(a.values), len(b.values)), np.nan)
    counts = np.zeros_like(grid, dtype=int)
    for i, va in enumerate(a.values):
        for j, vb in enumerate(b.values):
            stats = rate([r for r in rows if r.get(f"param:{a.name}") == va
                          and r.get(f"param:{b.name}") == vb])
            counts[i, j] = stats["n"]
            if stats["n"]:
                grid[i, j] = stats["rate"]
    fig, ax = plt.subplots(figsize=(1.0 + 0.8 * len(b.values), 1.2 + 0.6 * len(a.values)))
    im = ax.imshow(grid, origin="lower", vmin=0.0, vmax=1.0, cmap="RdYlGn", aspect="auto")
    for i in range(len(a.values)):
        for j in range(len(b.values)):
            text = "-" if not counts[i, j] else f"{grid[i, j]:.2f}\nn={counts[i, j]}"
            ax.text(j, i, text, ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(b.values)), [str(v) for v in b.values])
    ax.set_yticks(range(len(a.values)), [str(v) for v in a.values])
    ax.set_xlabel(axis_label(b.name))
    ax.set_ylabel(axis_label(a.name))
    fig.colorbar(im, ax=ax, label="P(converging)")
    others = ", ".join(x.name for x in sweep.axes[2:])
    ax.set_title("success rate" + (f" (pooled over {others})" if others else ""), fontsize=9)
    fig.tight_layout()
    return fig


def save_sweep_figures(sweep: LoadedSweep, rows: Sequence[Mapping[str, Any]],
                       out: Path) -> list[Path]:
    """``basin.png`` when something varies by level; ``heatmap.png`` for two or more."""
    plt = _plt()
    written = []
    if sweep.axes:
        fig = basin_figure(sweep, rows)
        fig.savefig(out / "basin.png", dpi=120)
        plt.close(fig)
        written.append(out / "basin.png")
    if len(sweep.axes) >= 2:
        fig = heatmap_figure(sweep, rows)
        fig.savefig(out / "heatmap.png", dpi=120)
        plt.close(fig)
        written.append(out / "heatmap.png")
    return written


def compare_figure(table: Sequence[Mapping[str, Any]]) -> Figure:
    """``circnav compare``: per entrant, the safe-convergence and the contact rate with
    their 95 % Wilson intervals, side by side."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(max(4.0, 1.6 * len(table) + 1.5), 3.6))
    names = [str(r["entrant"]) for r in table]
    for shift, key, label, colour in ((-0.18, "safe", "converging", "tab:green"),
                                      (0.18, "contact", "with contact", "tab:red")):
        rates = [r[f"{key}_rate"] if r[f"{key}_rate"] is not None else float("nan")
                 for r in table]
        low = [max(0.0, p - (r[f"{key}_ci95_low"] or 0.0)) if p == p else 0.0
               for p, r in zip(rates, table, strict=True)]
        high = [max(0.0, (r[f"{key}_ci95_high"] or 0.0) - p) if p == p else 0.0
                for p, r in zip(rates, table, strict=True)]
        xs = [k + shift for k in range(len(table))]
        ax.bar(xs, rates, width=0.34, color=colour, alpha=0.75, label=label)
        ax.errorbar(xs, rates, yerr=[low, high], fmt="none", ecolor="black", capsize=3)
    ax.set_xticks(range(len(table)), [f"{n}\n(n = {r['n']})" for n, r in
                                      zip(names, table, strict=True)])
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel("fraction of runs (95 % Wilson)")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def save_compare_figure(table: Sequence[Mapping[str, Any]], out: Path) -> Path:
    """``compare.png`` in ``out``."""
    fig = compare_figure(table)
    fig.savefig(out / "compare.png", dpi=120)
    _plt().close(fig)
    return out / "compare.png"
