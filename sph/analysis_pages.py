"""Figures and page assembly for the speed/accuracy, stability and lean-scene studies.

The numbers come from :mod:`sph.analysis` (pure functions on the case tables); this
module only draws them and writes the landing page's "Speed against accuracy" section.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable, Mapping

import numpy as np
import pandas as pd

from .analysis import (
    CLASSES,
    CLASS_COLOURS,
    KERNELS,
    _numeric,
    _sort_values,
    axis_value_text,
    convergence_orders,
    cost_model,
    cost_per_step,
    lean_sentence,
    length_comparison,
    orders_sentence,
    pareto_front,
    percent,
    recommendation,
    scale_effect,
    scale_sentence,
    snapshot_savings,
    stability_counts,
    stability_sentence,
    stability_table,
    tradeoff_sentence,
    usable,
)


# --------------------------------------------------------------------------- figures
def _plt():
    # no matplotlib.use() here: it would switch a notebook's inline backend off
    import matplotlib.pyplot as plt

    return plt


def _kernel_order(values: Iterable[str]) -> list[str]:
    values = list(dict.fromkeys(values))
    return [k for k in KERNELS if k in values] + [k for k in values if k not in KERNELS]


def pareto_figure(cases: pd.DataFrame, error: str = "error_l2_final"):
    """Error against wall time per kernel (log-log), Pareto front marked."""
    plt = _plt()
    table = usable(cases, error)
    front = table[pareto_front(table, error=error)].sort_values("wall_seconds")
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for kernel in _kernel_order(table["kernel"]):
        group = table[table["kernel"] == kernel].sort_values("wall_seconds")
        ax.plot(group["wall_seconds"], 100 * group[error], "o-", label=kernel, alpha=0.8)
        for _, row in group.iterrows():
            ax.annotate(str(int(row["particles_across"])), (row["wall_seconds"], 100 * row[error]),
                        textcoords="offset points", xytext=(3, 3), fontsize=7)
    ax.step(front["wall_seconds"], 100 * front[error], where="post", color="k", lw=1.5,
            label="Pareto front", zorder=0)
    ax.scatter(front["wall_seconds"], 100 * front[error], s=120, facecolors="none",
               edgecolors="k", zorder=3)
    ax.set(xscale="log", yscale="log", xlabel="wall time [s]",
           ylabel="relative L2 error at t_end [%]",
           title="Speed against accuracy (labels: particles across)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def convergence_figure(cases: pd.DataFrame, error: str = "error_l2_final"):
    """Error against particles across, with each kernel's least-squares fit."""
    plt = _plt()
    table = usable(cases, error)
    orders = convergence_orders(table, error=error).set_index("kernel")
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for kernel in _kernel_order(table["kernel"]):
        group = table[table["kernel"] == kernel].sort_values("particles_across")
        n = _numeric(group["particles_across"])
        line, = ax.plot(n, 100 * group[error], "o", alpha=0.8)
        fit = orders.loc[kernel]
        nn = np.geomspace(n.min(), n.max(), 20)
        ax.plot(nn, 100 * fit["error_constant"] * nn ** (-fit["order"]), "-",
                color=line.get_color(),
                label=f"{kernel}: order {fit['order']:.2f} ± {fit['order_stderr']:.2f}")
    ax.set(xscale="log", yscale="log", xlabel="particles across the diameter",
           ylabel="relative L2 error at t_end [%]",
           title="Convergence: error ~ C n^-order (least squares)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def cost_figure(cases: pd.DataFrame):
    """Left: cost per step against fluid particles (with a fitted slope);
    right: total cost against particles across."""
    plt = _plt()
    table = cost_per_step(cases)
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    for kernel in _kernel_order(table["kernel"]):
        group = table[table["kernel"] == kernel].sort_values("fluid_particles")
        left.plot(group["fluid_particles"], 1e3 * group["seconds_per_step"], "o-", label=kernel)
        right.plot(group["particles_across"], group["wall_seconds"], "o-", label=kernel)
    model = cost_model(cases)
    if np.isfinite(model["b"]):
        n = np.geomspace(_numeric(table["fluid_particles"]).min(),
                         _numeric(table["fluid_particles"]).max(), 20)
        left.plot(n, 1e3 * (model["a"] + model["b"] * n), "k--", label="fit a + b N")
    left.set(xscale="log", yscale="log", xlabel="fluid particles", ylabel="wall time per step [ms]",
             title=f"Per step: a = {1e6 * model['a']:.3g} µs + b N, b = {1e9 * model['b']:.3g} ns")
    right.set(xscale="log", yscale="log", xlabel="particles across",
              ylabel="total wall time [s]", title="Total cost to t_end")
    for ax in (left, right):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def stability_map(table: pd.DataFrame, kernel: str):
    """Coloured grid for one kernel: a row per axis, a cell per swept value,
    coloured by classification, labelled with the error or the divergence."""
    plt = _plt()
    from matplotlib.patches import Patch

    rows = table[table["kernel"] == kernel]
    axes = list(dict.fromkeys(rows["axis"]))
    width = max(len(set(rows[rows["axis"] == a]["value_text"])) for a in axes) if axes else 1
    fig, ax = plt.subplots(figsize=(1.3 * width + 2.5, 0.6 * len(axes) + 1.4))
    for i, axis in enumerate(axes):
        part = rows[rows["axis"] == axis]
        for j, value in enumerate(_sort_values(part["value"])):
            case = part[part["value"] == value].iloc[0]
            ax.add_patch(plt.Rectangle((j, i), 0.95, 0.9, color=CLASS_COLOURS[case["class"]]))
            label = percent(case["error"], 2) if case["class"] != "diverged" else \
                f"t={float(case['divergence_time']):.2g}s"
            ax.text(j + 0.47, i + 0.6, axis_value_text(value), ha="center", va="center",
                    fontsize=8, weight="bold")
            ax.text(j + 0.47, i + 0.28, label, ha="center", va="center", fontsize=6.5)
    ax.set_xlim(0, width)
    ax.set_ylim(0, len(axes))
    ax.set_yticks(np.arange(len(axes)) + 0.45, axes)
    ax.set_xticks([])
    ax.invert_yaxis()
    ax.set_title(f"Stability map, {kernel} (value; error or divergence time)")
    ax.legend(handles=[Patch(color=CLASS_COLOURS[c], label=c) for c in CLASSES],
              loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    for side in ("top", "right", "bottom", "left"):
        ax.spines[side].set_visible(False)
    fig.tight_layout()
    return fig


def lean_figure(lengths: pd.DataFrame, effect: pd.DataFrame):
    """Left: error with the long and short segment; right: the scale-effect
    ratio per smoothing choice."""
    plt = _plt()
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    labels = [f"{r.kernel} {int(r.particles_across)}" for r in lengths.itertuples()]
    x = np.arange(len(lengths))
    left.bar(x - 0.2, 100 * lengths["error_long"], 0.4, label="3 D segment")
    left.bar(x + 0.2, 100 * lengths["error_short"], 0.4, label="shortest segment")
    left.set_xticks(x, labels, rotation=45, ha="right", fontsize=8)
    left.set(yscale="log", ylabel="relative L2 error [%]", title="Segment length")
    left.legend(fontsize=8)
    for smoothing, group in (effect.groupby("smoothing") if len(effect) else ()):
        right.plot([f"{r.kernel} {r.particles}" for r in group.itertuples()], group["ratio"],
                   "o-", label=smoothing)
    right.axhline(1, color="k", lw=0.8)
    right.set(ylabel="error(D=1 mm) / error(D=2 mm)", title="Thesis scale effect")
    right.tick_params(axis="x", rotation=45, labelsize=8)
    if len(effect):
        right.legend(fontsize=8)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- loading / pages
FIXED_H = 1.73e-4  # the thesis's smoothing length [m]


def load_stability(extremes: Mapping[str, str | Path], axes: Mapping[str, str]) -> pd.DataFrame:
    """:func:`stability_table` from the extremes studies' cases.csv files."""
    return stability_table({name: pd.read_csv(path) for name, path in extremes.items()}, axes)


def load_lean(lean: Mapping[str, str | Path], fixed_h: float = FIXED_H):
    """(segment-length pairs, scale-effect table, snapshot savings) from the
    lean studies' files (keys as workflow/rules/analysis.smk names them)."""
    lengths = length_comparison(pd.read_csv(lean["lean_length_csv"]))
    parts = [pd.read_csv(lean[k]) for k in ("lean_fixed_h_csv", "thesis_csv") if lean.get(k)]
    effect = scale_effect(pd.concat(parts, ignore_index=True), fixed_h) if parts else pd.DataFrame()
    snapshots = snapshot_savings(lean["snapshot_case"]) if lean.get("snapshot_case") else None
    return lengths, effect, snapshots


def recommendation_display(rec: pd.DataFrame) -> pd.DataFrame:
    """The recommendation table as shown: target, setting, error, cost."""
    return pd.DataFrame({
        "target error": rec["target_text"],
        "cheapest setting": rec["setting"],
        "its error": [percent(e, 3) if r else "not reached" for e, r in zip(rec["error"], rec["reached"])],
        "wall time [s]": [f"{c:.3g}" if r else "not reached" for c, r in zip(rec["cost"], rec["reached"])],
    })


def write_landing_section(out: str | Path, tradeoff_csv: str | Path | None = None,
                          extremes: Mapping[str, str | Path] | None = None,
                          axes: Mapping[str, str] | None = None,
                          lean: Mapping[str, str | Path] | None = None,
                          report_dir: str | Path = "results/report") -> str:
    """The landing page's "Speed against accuracy" section (HTML fragment):
    Pareto figure, recommendation table, stability summary, lean savings,
    each with one sentence computed from this run's tables."""
    from sph.report import _escape, figure_to_data_uri, table_html

    plt = _plt()
    parts = ["<h2 id='speed-accuracy'>Speed against accuracy</h2>"]
    if tradeoff_csv:
        cases = pd.read_csv(tradeoff_csv)
        fig = pareto_figure(cases)
        parts += ["<h3>Pareto front (study <code>tradeoff</code>)</h3>",
                  f"<p>{_escape(tradeoff_sentence(cases))} "
                  f"{_escape(orders_sentence(convergence_orders(cases)))}</p>",
                  f"<img alt='Pareto front' src='{figure_to_data_uri(fig)}'>",
                  "<h4>Cheapest setting per target error</h4>",
                  table_html(recommendation_display(recommendation(cases))),
                  "<p><a href='tradeoff/analysis.html'>Trade-off analysis page</a></p>"]
        plt.close(fig)
    if extremes:
        table = load_stability(extremes, axes or {})
        parts += ["<h3>Stability (studies <code>extremes_*</code>)</h3>",
                  f"<p>{_escape(stability_sentence(table))}</p>",
                  table_html(stability_counts(table).reset_index()),
                  "<p><a href='extremes/analysis.html'>Stability maps per kernel</a></p>"]
    if lean:
        lengths, effect, snapshots = load_lean(lean)
        parts += ["<h3>Lean scenes (studies <code>lean_*</code>)</h3>",
                  f"<p>{_escape(lean_sentence(lengths, snapshots))} "
                  f"{_escape(scale_sentence(effect))}</p>",
                  "<p><a href='lean/analysis.html'>Lean-scene analysis page</a></p>"]
    text = "\n".join(parts) + "\n"
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return text
