"""Pulsatile (Womersley) flow: how many particles a Stokes layer needs, at what cost, and when
the quasi-steady model is good enough (studies with ``analysis: pulsatile``).

The studies drive the channel and the pipe from rest with F = F_v0 cos(omega t) (pure
oscillation, pulse_mean 0: the flow reverses, and there is no mean flow whose slow start-up
would dominate the error at large alpha) at Womersley numbers alpha = L sqrt(omega / nu), L
the half-width or radius, for two kernels and two resolutions each. What each case measured
(sph.scenes.pulsation): error_l2 over the last full period (normalised by the exact field's
largest norm over the period), and amplitude and phase of the flux, the centre-line velocity
and the wall shear stress against the exact series from rest; the flux and the wall stress
also against the exact flow through the particles' own quadrature (their mass-weighted means
are a midpoint rule, ``*_quadrature_bias`` its own error for the exact flow).

The Stokes layer is delta = sqrt(2 nu / omega) = sqrt(2) L / alpha; the particles per layer are
delta / dx = (particles_across / sqrt(2)) / alpha. The quasi-steady model (the Poiseuille
profile of the instantaneous force, sph.analytic.*.quasi_steady_velocity) is compared with the
exact periodic state here, without simulating.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

import numpy as np
import pandas as pd

from .tables import load_case

SCENES = ("poiseuille", "pipe")
TARGETS = (1e-2, 1e-3)  # error_l2 targets of the Stokes-layer resolution
QUASI_STEADY_LIMIT = 1e-2  # the quasi-steady model is "wrong" beyond this error
FITTED = ("flux", "centreline_velocity", "wall_shear_stress")
#: also against the exact flow through the particles' own quadrature (sph.scenes.pulsation)
SAMPLED = ("flux", "wall_shear_stress")
#: alpha from which the Stokes layer is thinner than L / sqrt(2): below, the section and not the
#: layer sets the resolution, and delta / dx is not the variable the error follows
LAYER_ALPHA = 2.0


def stokes_layer_per_dx(alpha, particles_across):
    """delta / dx = sqrt(2) L / alpha / (2 L / particles_across)."""
    return np.asarray(particles_across, dtype=float) / (math.sqrt(2.0) * np.asarray(alpha))


def case_row(ds, case: str) -> dict:
    attrs = ds.attrs
    row = {"case": case, "scene": attrs["scene"], "kernel": attrs["kernel"],
           "womersley": float(attrs.get("womersley") or np.nan),
           "particles_across": int(attrs["particles_across"]), "status": attrs["status"],
           "pulse_mean": float(attrs.get("pulse_mean", np.nan)),
           "wall_seconds": float(attrs.get("wall_seconds", np.nan)),
           "steps": int(attrs.get("steps", 0)), "fluid_particles": int(attrs.get("fluid_particles", 0)),
           "dt": float(attrs.get("dt", np.nan))}
    row["delta_per_dx"] = float(stokes_layer_per_dx(row["womersley"], row["particles_across"]))
    period = float(attrs.get("driving_period", np.nan))
    row["steps_per_period"] = period / row["dt"] if row["dt"] > 0 else np.nan
    row["error_l2"] = float(attrs.get("error_l2_last_period", np.nan))
    for name in FITTED:
        row[f"error_{name}_amplitude"] = float(attrs.get(f"{name}_amplitude_error", np.nan))
        row[f"{name}_phase_error_deg"] = float(attrs.get(f"{name}_phase_error", np.nan))
    for name in SAMPLED:  # against the exact flow through the particles' own quadrature
        row[f"error_{name}_amplitude_sampled"] = float(
            attrs.get(f"{name}_amplitude_error_sampled", np.nan))
        row[f"{name}_quadrature_bias"] = float(attrs.get(f"{name}_quadrature_bias", np.nan))
    if attrs["status"] != "completed":
        row["error_l2"] = np.nan
    row["seconds_per_step"] = row["wall_seconds"] / row["steps"] if row["steps"] else np.nan
    return row


def case_table(case_files: Mapping[str, str | Path]) -> pd.DataFrame:
    rows = [case_row(load_case(path), case) for case, path in case_files.items()]
    table = pd.DataFrame(rows)
    return table.sort_values(["scene", "womersley", "kernel", "particles_across"],
                             ignore_index=True) if len(table) else table


def orders(table: pd.DataFrame) -> pd.DataFrame:
    """Order of convergence of error_l2 between the resolutions of each scene, kernel and
    alpha: log(e_coarse / e_fine) / log(n_fine / n_coarse)."""
    rows = []
    done = table[table.error_l2.notna() & (table.error_l2 > 0)]
    for (scene, kernel, alpha), part in done.groupby(["scene", "kernel", "womersley"]):
        part = part.sort_values("particles_across")
        for (_, coarse), (_, fine) in zip(part.iloc[:-1].iterrows(), part.iloc[1:].iterrows()):
            rows.append({"scene": scene, "kernel": kernel, "womersley": alpha,
                         "particles_across": f"{coarse.particles_across} -> {fine.particles_across}",
                         "delta_per_dx": f"{coarse.delta_per_dx:.2g} -> {fine.delta_per_dx:.2g}",
                         "order": math.log(coarse.error_l2 / fine.error_l2)
                         / math.log(fine.particles_across / coarse.particles_across)})
    return pd.DataFrame(rows, columns=["scene", "kernel", "womersley", "particles_across",
                                       "delta_per_dx", "order"])


def layer_resolution(table: pd.DataFrame, targets=TARGETS) -> pd.DataFrame:
    """Particles per Stokes layer that reach each error target, per scene, kernel and alpha
    (alpha >= LAYER_ALPHA): from the two finest resolutions at that alpha, error_l2 = C n^-p
    (p their measured order) solved for the target, n = particles across the diameter, and
    delta / dx = n / (sqrt(2) alpha). ``extrapolated`` says whether n lies outside the
    resolutions measured."""
    rows = []
    done = table[(table.womersley >= LAYER_ALPHA) & table.error_l2.notna() & (table.error_l2 > 0)]
    for (scene, kernel, alpha), part in done.groupby(["scene", "kernel", "womersley"]):
        part = part.sort_values("particles_across").tail(2)
        if len(part) < 2:
            continue
        (n1, e1), (n2, e2) = zip(part.particles_across, part.error_l2)
        order = math.log(e1 / e2) / math.log(n2 / n1)
        for target in targets:
            need = n2 * (e2 / target) ** (1 / order) if order > 0 else math.nan
            rows.append({"scene": scene, "kernel": kernel, "womersley": alpha,
                         "error_target": target, "order": order, "particles_across": need,
                         "delta_per_dx": float(stokes_layer_per_dx(alpha, need)),
                         "extrapolated": not n1 <= need <= n2})
    return pd.DataFrame(rows, columns=["scene", "kernel", "womersley", "error_target", "order",
                                       "particles_across", "delta_per_dx", "extrapolated"])


def cheapest(table: pd.DataFrame, targets=TARGETS) -> pd.DataFrame:
    """Speed against accuracy per alpha: the fastest case (wall time) of each scene and alpha
    whose error_l2 is within each target (none: the most accurate one, marked)."""
    rows = []
    done = table[table.error_l2.notna()]
    for (scene, alpha), part in done.groupby(["scene", "womersley"]):
        for target in targets:
            good = part[part.error_l2 <= target]
            pick = (good if len(good) else part.nsmallest(1, "error_l2")).nsmallest(1, "wall_seconds")
            best = pick.iloc[0]
            rows.append({"scene": scene, "womersley": alpha, "error_target": target,
                         "reached": bool(len(good)), "kernel": best.kernel,
                         "particles_across": best.particles_across, "error_l2": best.error_l2,
                         "wall_seconds": best.wall_seconds})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- quasi-steady
def _section(scene: str, nodes: int = 64):
    """Gauss-Legendre nodes and weights (summing to 1) of the section, half-width or radius 1."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    if scene == "pipe":
        r = (x + 1.0) / 2.0
        return r, w * r
    return x, w / 2.0


def _module(scene: str):
    from sph.analytic import pulsatile_channel, pulsatile_pipe

    return pulsatile_pipe if scene == "pipe" else pulsatile_channel


def quasi_steady_error(scene: str, alpha: float, mean: float = 0.0, samples: int = 64) -> float:
    """Largest RMS over the section of quasi-steady minus exact periodic velocity over a
    period, over the largest RMS of the exact periodic velocity (L = nu = 1, F_o = 1)."""
    from sph.analytic.pulsatile import Waveform

    module, (points, weights) = _module(scene), _section(scene)
    waveform = Waveform(mean, alpha**2, [(1.0, 0.0)])
    times = waveform.period * np.arange(samples) / samples

    def rms(values):
        return float(np.sqrt(np.sum(weights * values**2)))

    exact = [module.periodic_velocity(points, t, 1.0, 1.0, waveform) for t in times]
    model = [module.quasi_steady_velocity(points, t, 1.0, 1.0, waveform) for t in times]
    return max(rms(m - e) for m, e in zip(model, exact)) / max(rms(e) for e in exact)


def quasi_steady_table(alphas=None, means=(0.0, 1.0)) -> pd.DataFrame:
    alphas = np.geomspace(0.25, 30.0, 25) if alphas is None else alphas
    return pd.DataFrame([{"scene": scene, "pulse_mean": mean, "womersley": float(a),
                          "error": quasi_steady_error(scene, float(a), mean)}
                         for scene in SCENES for mean in means for a in alphas])


def quasi_steady_onset(scene: str, mean: float = 0.0, limit: float = QUASI_STEADY_LIMIT) -> float:
    """The alpha from which the quasi-steady profile is wrong by more than ``limit``."""
    from scipy.optimize import brentq

    return float(brentq(lambda a: math.log(quasi_steady_error(scene, a, mean) / limit),
                        0.05, 50.0, xtol=1e-4))


# --------------------------------------------------------------------------- sentence
def sentence(table: pd.DataFrame, resolution: pd.DataFrame, onsets: Mapping) -> str:
    parts = []
    for scene in SCENES:
        if (scene, 0.0) in onsets:
            parts.append(f"the {'pipe' if scene == 'pipe' else 'channel'} from alpha = "
                         f"{onsets[(scene, 0.0)]:.2g} (pure oscillation; "
                         f"{onsets.get((scene, 1.0), math.nan):.2g} with F_o/F_s = 1)")
    text = ("The quasi-steady (Poiseuille) profile of the instantaneous force is wrong by more "
            f"than {100 * QUASI_STEADY_LIMIT:g} % (largest RMS deviation over a period, relative "
            "to the exact periodic flow's largest RMS) in " + " and in ".join(parts) + ".")
    for (scene, kernel), part in resolution.groupby(["scene", "kernel"]):
        spans = []
        for target in TARGETS:
            need = part[(part.error_target == target) & part.delta_per_dx.notna()]
            if len(need):
                low, high = need.delta_per_dx.min(), need.delta_per_dx.max()
                spans.append(f"{100 * target:g} % at {low:.2g}" + (
                    f"-{high:.2g}" if f"{high:.2g}" != f"{low:.2g}" else ""))
        if spans:
            alphas = ", ".join(f"{a:g}" for a in sorted(part.womersley.unique()))
            note = ("; extrapolated at the measured order beyond the finest run"
                    if part.extrapolated.any() else "")
            text += (f" {scene}, {kernel}: error_l2 reaches " + " and ".join(spans)
                     + f" particles per Stokes layer (alpha {alphas}{note}).")
    failed = table[table.status != "completed"]
    if len(failed):
        text += f" {len(failed)} case(s) did not complete: {', '.join(failed.case)}."
    return text


# --------------------------------------------------------------------------- figures
def _plt():
    import matplotlib.pyplot as plt

    return plt


def _plain_minor_ticks(ax):
    """No labels on the minor ticks of a log axis (they overlap over a short range)."""
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())


def _finest(table: pd.DataFrame, scene: str, alpha: float, kernel: str = "quintic"):
    part = table[(table.scene == scene) & (table.womersley == alpha) & (table.kernel == kernel)
                 & (table.status == "completed")]
    return part.nlargest(1, "particles_across").iloc[0] if len(part) else None


def profile_figure(case_files: Mapping[str, str | Path], table: pd.DataFrame, phases: int = 6):
    """Velocity profiles at several phases of the last period against the exact ones: the
    finest quintic case of each scene and alpha (SPH markers, exact lines), over the largest
    exact value."""
    plt = _plt()
    alphas = sorted(table.womersley.dropna().unique())
    fig, axes = plt.subplots(len(SCENES), max(len(alphas), 1), squeeze=False, sharey=True,
                             figsize=(3.2 * max(len(alphas), 1), 6.0), layout="constrained")
    for i, scene in enumerate(SCENES):
        for j, alpha in enumerate(alphas):
            ax, row = axes[i, j], _finest(table, scene, alpha)
            ax.set_title(f"{scene}, alpha = {alpha:g}", fontsize=9)
            if row is None:
                continue
            ds = load_case(case_files[row.case])
            coordinate = ds["velocity_profile"].dims[-1]
            x = ds[coordinate].values / (float(ds.attrs["diameter"]) / 2)
            t = ds.simulated_time.values
            last = np.nonzero(t >= float(ds.attrs["last_period_start"]) - 1e-12)[0]
            picks = last[np.linspace(0, len(last) - 1, phases, endpoint=False).astype(int)]
            scale = np.nanmax(np.abs(ds.velocity_profile_exact.values[last]))
            for k, index in enumerate(picks):
                colour = f"C{k}"
                ax.plot(x, ds.velocity_profile_exact.values[index] / scale, "-", color=colour, lw=1)
                ax.plot(x, ds.velocity_profile.values[index] / scale, "o", ms=3, mfc="none",
                        color=colour)
            ax.set_xlabel("r / R" if coordinate == "r" else "y / d")
    axes[0, 0].set_ylabel("u / max |u_exact| (channel)")
    axes[1, 0].set_ylabel("u / max |u_exact| (pipe)")
    fig.suptitle("Profiles at six phases of the last period: SPH (markers), exact (lines)",
                 fontsize=10)
    return fig


def series_figure(case_files: Mapping[str, str | Path], table: pd.DataFrame, alpha: float = 4.0):
    """Flux and wall shear stress over time against the exact series from rest, the finest
    quintic case of each scene at ``alpha``."""
    plt = _plt()
    fig, axes = plt.subplots(2, len(SCENES), squeeze=False, figsize=(11, 6), layout="constrained")
    for j, scene in enumerate(SCENES):
        row = _finest(table, scene, alpha)
        if row is None:
            continue
        ds = load_case(case_files[row.case])
        t = ds.simulated_time.values
        for i, (name, label) in enumerate((("flux", "flux"), ("wall_shear_stress",
                                                             "wall shear stress / rho"))):
            scale = float(np.nanmax(np.abs(ds[f"{name}_exact"].values)))
            ax = axes[i, j]
            ax.plot(t, ds[f"{name}_exact"].values / scale, "-", lw=1.2, label="exact (from rest)")
            ax.plot(t, ds[name].values / scale, "o", ms=3, mfc="none", label="SPH")
            ax.set(title=f"{scene}, alpha = {alpha:g}, {row.particles_across} across: {label}",
                   xlabel="t [s]", ylabel=f"{label} / its largest exact value")
            ax.axvline(float(ds.attrs["last_period_start"]), color="0.6", lw=0.8, ls=":")
            ax.legend(fontsize=8)
    return fig


def error_figure(table: pd.DataFrame):
    """error_l2 over the last period against alpha and against the particles per Stokes
    layer, one line per scene, kernel and resolution."""
    plt = _plt()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    done = table[table.error_l2.notna() & (table.error_l2 > 0)]
    markers = {"poiseuille": "o", "pipe": "s"}
    for (scene, kernel, across), part in done.groupby(["scene", "kernel", "particles_across"]):
        part = part.sort_values("womersley")
        style = dict(marker=markers.get(scene, "^"), mfc="none",
                     ls="-" if kernel == "quintic" else "--")
        label = f"{scene}, {kernel}, {across} across"
        left.plot(part.womersley, 100 * part.error_l2, label=label, **style)
        layer = part[part.womersley >= LAYER_ALPHA]
        right.plot(layer.delta_per_dx, 100 * layer.error_l2, label=label, **style)
    for ax in (left, right):
        ax.set(xscale="log", yscale="log", ylabel="error_l2, last period [%]")
        _plain_minor_ticks(ax)
        for target in TARGETS:
            ax.axhline(100 * target, color="0.6", lw=0.8, ls=":")
    left.set(xlabel="Womersley number alpha")
    right.set(xlabel="particles per Stokes layer, delta / dx (alpha >= 2)")
    left.legend(fontsize=7)
    return fig


def cost_figure(table: pd.DataFrame):
    """Speed against accuracy as a function of alpha: wall time against error_l2."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(SCENES), figsize=(11, 4.2), layout="constrained",
                             squeeze=False)
    done = table[table.error_l2.notna() & (table.error_l2 > 0)]
    for ax, scene in zip(axes[0], SCENES):
        part = done[done.scene == scene]
        for k, (alpha, group) in enumerate(part.groupby("womersley")):
            for kernel, marker in (("quintic", "o"), ("wendland", "s")):
                g = group[group.kernel == kernel].sort_values("particles_across")
                if len(g):
                    ax.plot(100 * g.error_l2, g.wall_seconds, marker=marker, mfc="none",
                            color=f"C{k}", label=f"alpha {alpha:g}, {kernel}")
        ax.set(xscale="log", yscale="log", xlabel="error_l2, last period [%]",
               ylabel="wall time [s]", title=scene)
        if len(part):
            ax.legend(fontsize=7)
    return fig


def quasi_steady_figure(quasi: pd.DataFrame, alphas=(0.25, 1.0, 2.0)):
    """Left: the quasi-steady model's error against alpha (exact, no simulation). Right: the
    quasi-steady pipe profile beside the exact periodic one at four phases, for a few alpha."""
    from sph.analytic.pulsatile import Waveform

    plt = _plt()
    fig, axes = plt.subplots(1, 1 + len(alphas), figsize=(3.6 * (1 + len(alphas)), 3.8),
                             layout="constrained")
    for (scene, mean), part in quasi.groupby(["scene", "pulse_mean"]):
        axes[0].plot(part.womersley, 100 * part.error, "-" if mean == 0 else "--",
                     label=f"{scene}, {'pure oscillation' if mean == 0 else 'F_o / F_s = 1'}")
    axes[0].axhline(100 * QUASI_STEADY_LIMIT, color="0.6", lw=0.8, ls=":")
    axes[0].set(xscale="log", yscale="log", xlabel="alpha", ylabel="quasi-steady error [%]",
                title="quasi-steady against exact")
    _plain_minor_ticks(axes[0])
    axes[0].legend(fontsize=7)
    r = np.linspace(0.0, 1.0, 101)
    from sph.analytic import pulsatile_pipe

    for ax, alpha in zip(axes[1:], alphas):
        waveform = Waveform(0.0, alpha**2, [(1.0, 0.0)])
        times = waveform.period * np.arange(4) / 8  # phases 0, 45, 90, 135 degrees
        exact = [pulsatile_pipe.periodic_velocity(r, t, 1.0, 1.0, waveform) for t in times]
        scale = max(np.abs(e).max() for e in exact)
        for k, (t, e) in enumerate(zip(times, exact)):
            ax.plot(r, e / scale, "-", color=f"C{k}", label=f"{45 * k} deg" if k < 4 else None)
            ax.plot(r, pulsatile_pipe.quasi_steady_velocity(r, t, 1.0, 1.0, waveform) / scale,
                    ":", color=f"C{k}")
        ax.set(title=f"pipe, alpha = {alpha:g}", xlabel="r / R", ylim=(-1.6, 1.6))
        ax.legend(fontsize=7, title="exact -, quasi-steady :", title_fontsize=7)
    axes[1].set_ylabel("u / max |u_exact|")
    return fig


def onsets(means=(0.0, 1.0)) -> dict:
    """(scene, pulse_mean) -> the alpha from which the quasi-steady model errs by > 1 %."""
    return {(scene, mean): quasi_steady_onset(scene, mean) for scene in SCENES for mean in means}


def write_landing_section(out: str | Path, case_files: Mapping[str, str | Path]) -> str:
    """HTML fragment for the landing page: the sentence and a link to the page."""
    from .report import _escape, write_fragment

    table = case_table(case_files)
    text = ("<h2 id='pulsatile'>Pulsatile (Womersley) flow</h2>\n"
            f"<p>{_escape(sentence(table, layer_resolution(table), onsets()))}</p>\n"
            "<p><a href='pulsatile/analysis.html'>Pulsatile flow page</a></p>\n")
    return write_fragment(out, text)
