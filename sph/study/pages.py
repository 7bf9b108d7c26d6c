"""Figures and page assembly for the speed/accuracy, stability and lean-scene
analyses (the studies whose ``analysis`` option is tradeoff, stability or lean).

The numbers come from :mod:`sph.study.analysis` and :mod:`sph.study.lean`, the
sentences from :mod:`sph.study.sentences`; this module only draws them, loads
the case tables of every study that feeds a page, and writes the landing
page's "Speed against accuracy" section. Figures of the speed/accuracy page
have one panel per scene.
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
    pareto_front,
    percent,
    recommendation,
    scene_groups,
    stability_counts,
    stability_table,
    usable,
)
from .formatting import significant
from .lean import length_comparison, scale_effect, snapshot_savings
from .sentences import (lean_sentence, orders_sentence, scale_sentence, stability_sentence,
                        tradeoff_sentence)


# --------------------------------------------------------------------------- figures
def _plt():
    # no matplotlib.use() here: it would switch a notebook's inline backend off
    import matplotlib.pyplot as plt

    return plt


def _kernel_order(values: Iterable[str]) -> list[str]:
    values = list(dict.fromkeys(values))
    return [k for k in KERNELS if k in values] + [k for k in values if k not in KERNELS]


def _scene_panels(plt, cases: pd.DataFrame):
    """A figure with one panel per scene of ``cases``: (fig, [(scene, rows, ax)])."""
    groups = scene_groups(cases)
    fig, axes = plt.subplots(1, len(groups), figsize=(6.5 * len(groups), 4.5), squeeze=False)
    return fig, [(scene, part, ax) for (scene, part), ax in zip(groups, axes[0])]


def _scene_title(title: str, scene: str) -> str:
    return f"{title}, scene {scene}" if scene else title


def pareto_figure(cases: pd.DataFrame, error: str = "error_l2_final"):
    """Error against wall time per kernel (log-log), Pareto front marked; one
    panel per scene."""
    plt = _plt()
    fig, panels = _scene_panels(plt, usable(cases, error))
    for scene, table, ax in panels:
        front = table[pareto_front(table, error=error)].sort_values("wall_seconds")
        for kernel in _kernel_order(table["kernel"]):
            group = table[table["kernel"] == kernel].sort_values("wall_seconds")
            ax.plot(group["wall_seconds"], 100 * group[error], "o-", label=kernel, alpha=0.8)
            for _, row in group.iterrows():
                ax.annotate(str(int(row["particles_across"])),
                            (row["wall_seconds"], 100 * row[error]),
                            textcoords="offset points", xytext=(3, 3), fontsize=7)
        ax.step(front["wall_seconds"], 100 * front[error], where="post", color="k", lw=1.5,
                label="Pareto front", zorder=0)
        ax.scatter(front["wall_seconds"], 100 * front[error], s=120, facecolors="none",
                   edgecolors="k", zorder=3)
        ax.set(xscale="log", yscale="log", xlabel="wall time [s]",
               ylabel="relative L2 error at t_end [%]",
               title=_scene_title("Speed against accuracy (labels: particles across)", scene))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def convergence_figure(cases: pd.DataFrame, error: str = "error_l2_final"):
    """Error against particles across, with each kernel's least-squares fit;
    one panel per scene."""
    plt = _plt()
    fig, panels = _scene_panels(plt, usable(cases, error))
    for scene, table, ax in panels:
        orders = convergence_orders(table.drop(columns="scene", errors="ignore"),
                                    error=error).set_index("kernel")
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
               title=_scene_title("Convergence: error ~ C n^-order (least squares)", scene))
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


def stability_map(table: pd.DataFrame, kernel: str, scene: str | None = None):
    """Coloured grid for one kernel (of one scene, if given): a row per axis,
    a cell per swept value, coloured by classification, labelled with the
    error or the divergence."""
    plt = _plt()
    from matplotlib.patches import Patch

    rows = table[table["kernel"] == kernel]
    if scene is not None and "scene" in rows:
        rows = rows[rows["scene"] == scene]
    axes = list(dict.fromkeys(rows["axis"]))
    # at least four cells wide: the title of a one-value map (the pipe's) would be cropped
    width = max([len(set(rows[rows["axis"] == a]["value_text"])) for a in axes] + [4])
    fig, ax = plt.subplots(figsize=(1.3 * width + 2.5, 0.6 * len(axes) + 1.4))
    for i, axis in enumerate(axes):
        part = rows[rows["axis"] == axis]
        for j, value in enumerate(_sort_values(part["value"])):
            case = part[part["value"] == value].iloc[0]
            ax.add_patch(plt.Rectangle((j, i), 0.95, 0.9, color=CLASS_COLOURS[case["class"]]))
            label = (f"t={float(case['divergence_time']):.2g}s" if case["class"] == "diverged"
                     else f"{percent(case['error'], 2)} t={float(case['clumping_time']):.2g}s"
                     if case["class"] == "clumped" else percent(case["error"], 2))
            ax.text(j + 0.47, i + 0.6, axis_value_text(value), ha="center", va="center",
                    fontsize=8, weight="bold")
            ax.text(j + 0.47, i + 0.28, label, ha="center", va="center", fontsize=6.5)
    ax.set_xlim(0, width)
    ax.set_ylim(0, len(axes))
    ax.set_yticks(np.arange(len(axes)) + 0.45, axes)
    ax.set_xticks([])
    ax.invert_yaxis()
    ax.set_title(_scene_title(f"Stability map, {kernel}", scene or "")
                 + " (value; error, clumping or divergence time)")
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


def read_tables(studies: Mapping[str, str | Path]) -> pd.DataFrame:
    """The cases.csv of several studies as one table (each row keeps its
    ``study``; a table written without one gets the study's name)."""
    parts = []
    for name, path in studies.items():
        table = pd.read_csv(path)
        if "study" not in table:
            table.insert(0, "study", name)
        parts.append(table)
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def load_tradeoff(studies: Mapping[str, str | Path]) -> pd.DataFrame:
    """The case tables of every ``analysis: tradeoff`` study, as one table
    (study -> cases.csv; the page splits it by scene)."""
    return read_tables(studies)


def load_stability(studies: Mapping[str, str | Path], axes: Mapping[str, str]) -> pd.DataFrame:
    """:func:`stability_table` from the stability studies' cases.csv files
    (study -> path; ``axes``: study -> the column it sweeps)."""
    return stability_table({name: pd.read_csv(path) for name, path in studies.items()}, axes)


def load_lean(length: Mapping[str, str | Path] | None = None,
              scale: Mapping[str, str | Path] | None = None,
              snapshot_case: str | Path | None = None, fixed_h: float = FIXED_H):
    """(segment-length pairs, scale-effect table, snapshot savings) from the
    lean studies' files, as :func:`sph.study.lean_inputs` names them:
    ``length`` and ``scale`` map study -> cases.csv."""
    lengths = length_comparison(read_tables(length)) if length else pd.DataFrame()
    effect = scale_effect(read_tables(scale), fixed_h) if scale else pd.DataFrame()
    snapshots = snapshot_savings(snapshot_case) if snapshot_case else None
    return lengths, effect, snapshots


def recommendation_display(rec: pd.DataFrame) -> pd.DataFrame:
    """The recommendation table as shown: (scene,) target, setting, error, cost."""
    scene = {"scene": rec["scene"]} if "scene" in rec else {}
    return pd.DataFrame({
        **scene,
        "target error": rec["target_text"],
        "cheapest setting": rec["setting"],
        "its error": [percent(e, 3) if r else "not reached" for e, r in zip(rec["error"], rec["reached"])],
        "wall time [s]": [significant(c) if r else "not reached" for c, r in zip(rec["cost"], rec["reached"])],
    })


def _studies_code(studies: Iterable[str]) -> str:
    return ", ".join(f"<code>{s}</code>" for s in studies)


def write_landing_section(out: str | Path, tradeoff: Mapping[str, str | Path] | None = None,
                          stability: Mapping[str, str | Path] | None = None,
                          axes: Mapping[str, str] | None = None,
                          lean: Mapping | None = None,
                          report_dir: str | Path = "results/report") -> str:
    """The landing page's "Speed against accuracy" section (HTML fragment):
    Pareto figure, recommendation table, stability summary, lean savings,
    each with sentences computed from this run's tables. ``tradeoff`` and
    ``stability`` map study -> cases.csv, ``lean`` is :func:`sph.study.lean_inputs`."""
    from .report import _escape, figure_to_data_uri, table_html, write_fragment

    plt = _plt()
    parts = ["<h2 id='speed-accuracy'>Speed against accuracy</h2>"]
    if tradeoff:
        cases = load_tradeoff(tradeoff)
        fig = pareto_figure(cases)
        parts += [f"<h3>Pareto front (studies {_studies_code(tradeoff)})</h3>",
                  f"<p>{_escape(tradeoff_sentence(cases))} "
                  f"{_escape(orders_sentence(convergence_orders(cases)))}</p>",
                  f"<img alt='Pareto front' src='{figure_to_data_uri(fig)}'>",
                  "<h4>Cheapest setting per target error</h4>",
                  table_html(recommendation_display(recommendation(cases))),
                  "<p><a href='tradeoff/analysis.html'>Trade-off analysis page</a></p>"]
        plt.close(fig)
    if stability:
        table = load_stability(stability, axes or {})
        parts += [f"<h3>Stability (studies {_studies_code(stability)})</h3>",
                  f"<p>{_escape(stability_sentence(table))}</p>",
                  table_html(stability_counts(table).reset_index()),
                  "<p><a href='extremes/analysis.html'>Stability maps per kernel</a></p>"]
    if lean:
        lengths, effect, snapshots = load_lean(lean.get("length"), lean.get("scale"),
                                               lean.get("snapshot_case"))
        names = dict.fromkeys([*lean.get("length", {}), *lean.get("scale", {})])
        parts += [f"<h3>Lean scenes (studies {_studies_code(names)})</h3>",
                  f"<p>{_escape(lean_sentence(lengths, snapshots))} "
                  f"{_escape(scale_sentence(effect))}</p>",
                  "<p><a href='lean/analysis.html'>Lean-scene analysis page</a></p>"]
    text = "\n".join(parts) + "\n"
    return write_fragment(out, text)
