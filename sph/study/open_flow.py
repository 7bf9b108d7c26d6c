"""The open duct (scenes open_channel and open_pipe, studies with ``analysis: open``):
the Hagen-Poiseuille law, the development length against Durst et al. 2005, the health of
the open ends over many flow-through times and their cost against the periodic segment.

Every number comes from the case files (sph.scenes.open_flow, sph.open_ends): the steady
flow rate is the mean of the mid-length flow rate over the last quarter of the outputs, the
development length the 99 % point of the development ratio (the centre line against the
developed speed of the local flux) averaged over the same outputs; beside each, its
batch error (batch_error: the scatter of five consecutive batches of those outputs, an
estimate of how far another run of the same case, perturbed at round-off, may read).
Beside Durst et al.'s correlation, the development length of the flat-inlet Navier-Stokes
solution at the same Re (sph.study.entrance_reference): the correlation is a fit of such
solutions, a few percent from them where it blends its limits.
"""
from __future__ import annotations

import dataclasses
from functools import lru_cache
from pathlib import Path
from typing import Mapping

import numpy as np
import pandas as pd

from ..scenes import module as scene_module
from ..scenes.open_flow import developed_window, entrance_length
from ..scenes.open_flow import steady_part as _last  # the outputs the steady means average
from . import entrance_reference
from .tables import load_case

OPEN_SCENES = ("open_channel", "open_pipe")
TARGETS = {"flow_rate": 0.01, "pressure_along_x": 0.01, "start_up": 0.01, "entrance_length": 0.05,
           "buffer_pressure": 0.01}


#: consecutive batches of the steady outputs whose scatter estimates the standard error of
#: a steady mean (batch means). A run's acoustic and particle noise makes its readings
#: scatter from run to run: the 3D plug pipe at Re 10, 8 across, read L_e / D = 0.771,
#: 0.824, 0.845 and 0.856 with kernel-sum offsets of 0, +-8.3e-4 kg/m^3 and the first
#: shift's (density changes of 1e-6), a standard deviation of 4.1 % of Durst's length; its
#: batch error is 5.2 %
BATCHES = 5


def batch_error(values: np.ndarray, reduce=lambda mean: mean) -> float:
    """Standard error of ``reduce`` of the mean of the steady outputs ``values`` (their
    first axis), from BATCHES consecutive batches: the standard deviation of the batches'
    readings over sqrt(BATCHES); NaN with fewer than BATCHES outputs."""
    values = np.asarray(values, dtype=float)
    if len(values) < BATCHES:
        return np.nan
    readings = [reduce(np.nanmean(batch, axis=0))
                for batch in np.array_split(values, BATCHES)]
    return float(np.std(readings, ddof=1) / np.sqrt(BATCHES))


def _mean_factor(scene: str) -> float:
    """Mean speed / centre-line speed of the scene's developed flow (its Duct)."""
    return scene_module(scene).DUCT.mean_factor


def _axisymmetric(scene: str) -> bool:
    return scene_module(scene).DUCT.dim == 3


@lru_cache(maxsize=None)
def _flat_inlet(reynolds: float, axisymmetric: bool) -> entrance_reference.Development:
    return entrance_reference.development(reynolds, axisymmetric)


#: flat-inlet solutions read from a file of write_table's (load_references), by key
_STORED: dict[tuple[float, bool], entrance_reference.Development] = {}


def _key(scene: str, reynolds: float) -> tuple[float, bool]:
    return float(f"{reynolds:.10g}"), _axisymmetric(scene)


def flat_inlet(scene: str, reynolds: float) -> entrance_reference.Development:
    """The flat-inlet Navier-Stokes development of the scene's duct at ``reynolds``
    (cached: several resolutions share one; read from a file by load_references)."""
    key = _key(scene, reynolds)
    return _STORED[key] if key in _STORED else _flat_inlet(*key)


def case_row(ds, case: str) -> dict:
    a = ds.attrs
    nu, rho = float(a["viscosity"]), float(a["density"])
    diameter, length = float(a["diameter"]), float(a["segment_length"])
    mean_factor = _mean_factor(a["scene"])
    row = {"case": case, "scene": a["scene"], "inlet": a["inlet"], "kernel": a["kernel"],
           "particles_across": int(a["particles_across"]), "status": a["status"],
           "length_over_d": length / diameter, "t_end": float(a["t_end"]),
           "reynolds": mean_factor * float(a["reference_speed"]) * diameter / nu,
           "steps": int(a["steps"]), "wall_seconds": float(a["wall_seconds"]),
           "fluid_particles": int(a["fluid_particles"]),
           "pressure_drop": float(a.get("pressure_drop_applied", np.nan)),
           # the lattice's health (sph.solver._clumping): a void or a clump at the inlet
           "closest_pair_spacing_min": float(a.get("closest_pair_spacing_min", np.nan)),
           "clumping_time": float(a.get("clumping_time", np.nan))}
    row["flow_throughs"] = row["t_end"] * mean_factor * float(a["reference_speed"]) / length
    steps = max(row["steps"], 1)
    row["microseconds_per_particle_step"] = 1e6 * row["wall_seconds"] / (steps * row["fluid_particles"])
    if a["status"] != "completed" or ds.sizes.get("time", 0) == 0:
        return row
    expected = float(a["developed_flow_rate"])
    if row["inlet"] == "pressure":  # the developed flow rate is Hagen-Poiseuille's of dp
        row["flow_rate_hp"] = expected
    flow = float(np.mean(_last(ds.flow_rate.values)))
    row["flow_rate"] = flow
    row["flow_rate_error"] = flow / expected - 1
    row["flow_rate_spread"] = batch_error(_last(ds.flow_rate.values)) / expected
    row["mass_balance_error"] = float(np.abs(ds.mass_balance_error.values).max())
    row["particles_created"] = int(ds.particles_created.values[-1])
    row["particles_removed"] = int(ds.particles_removed.values[-1])
    count = ds.particles_in_domain.values
    row["count_drift"] = float((count.max() - count.min()) / count[0])
    inlet = ds.particles_inlet.values
    row["inlet_buffer_min_over_initial"] = float(inlet.min() / inlet[0])
    dp = row["pressure_drop"]
    if row["inlet"] == "pressure":
        line = _last(ds.pressure_along_x.values).mean(axis=0)
        x = ds.x.values
        keep = (x > float(a["support_radius"])) & (x < length - float(a["support_radius"]))
        row["pressure_line_error"] = float(np.nanmax(np.abs(line - dp * (1 - x / length))[keep]) / dp)
        slab = 0.5 * float(a["support_radius"])  # the slab's mid-point next to each plane
        for end, expected_p in (("inlet", dp * (1 - slab / length)), ("outlet", dp * slab / length)):
            measured = float(np.mean(_last(ds[f"pressure_at_{end}"].values)))
            row[f"pressure_at_{end}_error"] = (measured - expected_p) / dp
        row["start_up_error"] = float(np.nanmax(ds.error_l2.values))
        row["steady_error_l2"] = float(np.nanmax(_last(ds.error_l2.values)))
    else:
        durst = float(a["durst_entrance_length"])
        solution = flat_inlet(row["scene"], row["reynolds"])
        reference = solution.length_over_d()
        measured = float(a["entrance_length"]) / diameter
        # the whole line against the solution's: its convergence does not hang on where a
        # nearly flat tail crosses 0.99
        line = np.nanmean(_last(ds.development_along_x.values), axis=0)
        deviation = line - np.interp(ds.x.values / diameter, solution.x_over_d, solution.ratio)
        row.update(entrance_length_over_d=measured,
                   durst_over_d=durst / diameter,
                   entrance_length_error=float(a["entrance_length"]) / durst - 1,
                   entrance_length_spread=batch_error(
                       _last(ds.development_along_x.values),
                       lambda batch: entrance_length(ds.x.values, batch, 1.0)) / durst,
                   flat_inlet_over_d=reference,
                   flat_inlet_error=measured / reference - 1,
                   durst_against_flat_inlet=durst / diameter / reference - 1,
                   development_line_error=float(np.nanmax(np.abs(deviation))),
                   development_line_rms=float(np.sqrt(np.nanmean(deviation**2))),
                   downstream_deficit=float(a.get("development_downstream", np.nan)) - 1)
        # Durst et al.'s "99 % of its fully developed value" read with the flow's own
        # developed value (the ratio one to two diameters before the outlet) instead of 1:
        # near the tail the 99 % point moves ~2 % per 0.1 % of that value, so a developed
        # profile 0.1 % off the parabola shows in L_e at 20x
        own = entrance_length(ds.x.values, line, 1 + row["downstream_deficit"]) / diameter
        row.update(own_developed_over_d=own, own_developed_error=own / (durst / diameter) - 1,
                   own_developed_flat_inlet_error=own / reference - 1)
        # what the ratio cannot see, since it divides by the local flux of volumes m / rho:
        # particles gathering downstream with their density unchanged (the open ends' known
        # defect, README), which leaves the flow there slower than the inflow. Both one to
        # two diameters before the outlet
        low, high = developed_window(length, diameter)
        downstream = (ds.x.values >= low) & (ds.x.values <= high)
        if row["inlet"] == "plug":  # its developed centre line is the plug's reference speed
            centre = np.nanmean(_last(ds.centreline_along_x.values), axis=0)
            row["centreline_against_inflow"] = float(
                np.nanmean(centre[downstream]) / float(a["reference_speed"]) - 1)
        row["downstream_crowding"] = crowding(ds, low, high)
    return row


def crowding(ds, x_low: float, x_high: float) -> float:
    """Fluid particles between x_low and x_high in the last snapshot over those in the
    first, minus 1: their count per volume against the start's lattice (0 while the
    particles fill the duct as their densities say; the densities change by ~dp /
    (rho0 c0^2), about 1 %)."""
    if ds.sizes.get("snapshot", 0) < 2 or "particle_kind" not in ds:
        return np.nan
    ends = [0, ds.sizes["snapshot"] - 1]
    x = ds.position_x.isel(snapshot=ends).values
    inside = (ds.particle_kind.isel(snapshot=ends).values == 0) & (x >= x_low) & (x <= x_high)
    first, last = inside.sum(axis=1)
    return float(last / first - 1) if first else np.nan


def case_table(case_files: Mapping[str, str | Path]) -> pd.DataFrame:
    rows = []
    for case, path in case_files.items():
        ds = load_case(path)
        if ds.attrs.get("scene") in OPEN_SCENES:
            rows.append(case_row(ds, case))
        else:  # the periodic segment at the same resolution, for the cost
            a = ds.attrs
            rows.append({"case": case, "scene": a["scene"], "inlet": "periodic",
                         "particles_across": int(a["particles_across"]), "status": a["status"],
                         "steps": int(a["steps"]), "wall_seconds": float(a["wall_seconds"]),
                         "fluid_particles": int(a["fluid_particles"]),
                         "microseconds_per_particle_step": 1e6 * float(a["wall_seconds"])
                         / (max(int(a["steps"]), 1) * int(a["fluid_particles"]))})
    return pd.DataFrame(rows)


def hagen_poiseuille(table: pd.DataFrame) -> pd.DataFrame:
    columns = ["scene", "particles_across", "pressure_drop", "flow_rate", "flow_rate_hp",
               "flow_rate_error", "flow_rate_spread", "pressure_line_error", "steady_error_l2",
               "start_up_error",
               "pressure_at_inlet_error", "pressure_at_outlet_error"]
    rows = table[(table.get("inlet") == "pressure") & (table.status == "completed")]
    return rows[[c for c in columns if c in rows]].sort_values(["scene", "pressure_drop", "particles_across"])


def entrance_lengths(table: pd.DataFrame) -> pd.DataFrame:
    columns = ["scene", "reynolds", "particles_across", "entrance_length_over_d", "durst_over_d",
               "entrance_length_error", "entrance_length_spread", "flat_inlet_over_d",
               "flat_inlet_error",
               "durst_against_flat_inlet", "development_line_error", "development_line_rms",
               "downstream_deficit", "own_developed_over_d", "own_developed_error",
               "own_developed_flat_inlet_error", "centreline_against_inflow",
               "downstream_crowding", "flow_rate_error", "flow_rate_spread"]
    rows = table[(table.get("inlet") == "plug") & (table.status == "completed")]
    return rows[[c for c in columns if c in rows]].sort_values(["scene", "reynolds", "particles_across"])


def health(table: pd.DataFrame) -> pd.DataFrame:
    columns = ["scene", "inlet", "reynolds", "particles_across", "status", "flow_throughs",
               "particles_created", "particles_removed", "count_drift",
               "inlet_buffer_min_over_initial", "mass_balance_error",
               "pressure_at_inlet_error", "pressure_at_outlet_error", "closest_pair_spacing_min",
               "clumping_time"]
    rows = table[table.inlet != "periodic"]
    return rows[[c for c in columns if c in rows]].sort_values(["scene", "inlet", "reynolds", "particles_across"])


def cost(table: pd.DataFrame) -> pd.DataFrame:
    columns = ["scene", "inlet", "particles_across", "fluid_particles", "steps", "wall_seconds",
               "microseconds_per_particle_step"]
    return table[[c for c in columns if c in table]].sort_values(["particles_across", "scene"])


def sentence(table: pd.DataFrame) -> str:
    parts = []
    hp = hagen_poiseuille(table)
    if len(hp):
        parts.append(_hagen_poiseuille_text(hp))
    entrance = entrance_lengths(table)
    if len(entrance):
        finest = entrance.loc[entrance.groupby(["scene", "reynolds"]).particles_across.idxmax()]
        text = ", ".join(f"{r.scene} Re {r.reynolds:.3g}: {100 * r.entrance_length_error:+.2g} %"
                         f"{_spread_text(getattr(r, 'entrance_length_spread', np.nan))} "
                         f"({100 * r.flat_inlet_error:+.2g} % against the flat-inlet Navier-Stokes "
                         f"solution; the correlation is {100 * r.durst_against_flat_inlet:+.2g} % from it"
                         + _downstream_text(r) + ")"
                         for r in finest.itertuples())
        parts.append(f"the development length against Durst et al. 2005 at the finest "
                     f"resolution (target 5 %): {text}")
    return "; ".join(parts) + "." if parts else "No open-duct case completed."


def _hagen_poiseuille_text(hp: pd.DataFrame) -> str:
    """The pressure-driven part of the sentence: per scene at its finest resolution (a
    coarser run's larger error says nothing of the targets' resolution), the worst flow-rate
    and start-up errors over its pressure drops."""
    finest = hp[hp.particles_across == hp.groupby("scene").particles_across.transform("max")]
    scenes = []
    for scene, rows in finest.groupby("scene"):
        text = (f"{scene} {rows.particles_across.iloc[0]} across: flow rate within "
                f"{100 * rows.flow_rate_error.abs().max():.2g} %")
        if "start_up_error" in rows:
            text += f", start-up within {100 * rows.start_up_error.max():.2g} %"
        scenes.append(text + f" ({len(rows)} pressure drop{'s' if len(rows) > 1 else ''})")
    return ("Pressure-driven, against Hagen-Poiseuille's flow rate and the start-up series at "
            "the finest resolution (targets 1 %): " + ", ".join(scenes))


def _spread_text(spread: float) -> str:
    """" +- s % (batch error)" of a reading, or nothing where it is unknown."""
    return f" ± {100 * spread:.2g} % (batch error)" if np.isfinite(spread) else ""


def _downstream_text(row) -> str:
    """The entrance sentence's note on the developed flow near the outlet (where particles
    that gather with their density unchanged would show: README, open ends)."""
    centre = getattr(row, "centreline_against_inflow", np.nan)
    if not np.isfinite(centre):
        return ""
    return (f"; against its own developed value {100 * row.own_developed_error:+.2g} %; near the "
            f"outlet the centre line {100 * centre:+.2g} % against the inflow's developed one, the "
            f"particles per volume {100 * row.downstream_crowding:+.2g} % against the start")


def _plt():
    import matplotlib.pyplot as plt
    return plt


def centreline_figure(case_files: Mapping[str, str | Path], table: pd.DataFrame):
    """The development ratio (centre-line speed over the developed one of the local flux)
    along x and x / (D Re) for each plug case: where the periodic segment (the developed
    flow) is enough, with Durst et al.'s L_e marked and the flat-inlet Navier-Stokes
    solution at each Re dashed."""
    plt = _plt()
    rows = table[(table.get("inlet") == "plug") & (table.status == "completed")]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for (scene, reynolds), _ in rows.groupby(["scene", "reynolds"]):
        reference = flat_inlet(scene, reynolds)
        label = f"{scene} Re {reynolds:.3g}, flat-inlet Navier-Stokes"
        axes[0].plot(reference.x_over_d, reference.ratio, "k--", lw=0.8, label=label)
        axes[1].semilogy(reference.x_over_d / reynolds, np.abs(1 - reference.ratio), "k--", lw=0.8)
    for row in rows.itertuples():
        ds = load_case(case_files[row.case])
        line = np.nanmean(_last(ds.development_along_x.values), axis=0)
        x = ds.x.values / ds.attrs["diameter"]
        label = f"{row.scene} Re {row.reynolds:.3g}, {row.particles_across} across"
        axes[0].plot(x, line, label=label)
        axes[1].semilogy(x / row.reynolds, np.abs(1 - line), label=label)
        axes[0].axvline(row.durst_over_d, color="grey", ls=":", lw=0.8)
    axes[0].axhline(0.99, color="k", lw=0.5)
    axes[0].set(xlabel="x / D", ylabel="u_centre / u_developed", title="development from a plug inflow (Durst L_e dotted)")
    axes[1].axhline(0.01, color="k", lw=0.5)
    axes[1].set_ylim(bottom=1e-4)
    axes[1].set(xlabel="x / (D Re)", ylabel="|1 - u_centre / u_developed|", title="how far the profile is from developed")
    axes[0].legend(fontsize=7)
    return fig


def hagen_poiseuille_figure(case_files: Mapping[str, str | Path], table: pd.DataFrame):
    """The flow rate against dp with Hagen-Poiseuille's line, and the pressure along x."""
    plt = _plt()
    rows = table[(table.get("inlet") == "pressure") & (table.status == "completed")]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for scene, group in rows.groupby("scene"):
        for across, sub in group.groupby("particles_across"):
            axes[0].plot(sub.pressure_drop, sub.flow_rate / sub.flow_rate_hp, "o",
                         label=f"{scene}, {across} across")
    axes[0].axhline(1.0, color="k", lw=0.8)
    axes[0].axhspan(0.99, 1.01, color="grey", alpha=0.2)
    axes[0].set(xlabel="dp (Pa)", ylabel="Q / Q_Hagen-Poiseuille", title="flow rate against the pressure drop")
    for row in rows.itertuples():
        ds = load_case(case_files[row.case])
        length = ds.attrs["segment_length"]
        line = _last(ds.pressure_along_x.values).mean(axis=0) / row.pressure_drop
        axes[1].plot(ds.x.values / length, line, label=f"{row.scene} {row.particles_across} across, dp {row.pressure_drop:.2g}")
    axes[1].plot([0, 1], [1, 0], "k:", lw=0.8)
    axes[1].set(xlabel="x / L", ylabel="p / dp", title="pressure along the duct")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=6)
    return fig


def health_figure(case_files: Mapping[str, str | Path], table: pd.DataFrame):
    """Particle count and pressures next to the planes over flow-through times."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for row in table[table.inlet != "periodic"].itertuples():
        ds = load_case(case_files[row.case])
        if ds.sizes.get("time", 0) == 0:
            continue
        a = ds.attrs
        mean_speed = _mean_factor(a["scene"]) * a["reference_speed"]
        through = ds.time.values * mean_speed / a["segment_length"]
        label = f"{row.scene} {row.inlet} Re {row.reynolds:.3g}, {row.particles_across}"
        axes[0].plot(through, ds.particles_in_domain.values / ds.particles_in_domain.values[0], label=label)
        if row.inlet == "pressure":
            axes[1].plot(through, ds.pressure_at_inlet.values / row.pressure_drop, label=label + " inlet")
            axes[1].plot(through, ds.pressure_at_outlet.values / row.pressure_drop, "--", label=label + " outlet")
    axes[0].set(xlabel="flow-through times", ylabel="particles / initial", title="particles in the domain")
    axes[1].set(xlabel="flow-through times", ylabel="p / dp (fluid next to the plane)", title="pressure next to the planes")
    axes[0].legend(fontsize=6)
    axes[1].legend(fontsize=6)
    return fig


def axial_figure(ds):
    """A case page's developing flow: the centre-line speed and the pressure along the
    duct at a few output times (None for a case without open ends)."""
    if "centreline_along_x" not in ds or ds.sizes.get("time", 0) == 0:
        return None
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    x = ds.x.values / ds.attrs["diameter"]
    times = np.unique(np.linspace(0, ds.sizes["time"] - 1, 5).astype(int))
    for k in times:
        label = f"t = {ds.time.values[k]:.3g} s"
        axes[0].plot(x, ds.centreline_along_x.values[k], label=label)
        axes[1].plot(x, ds.pressure_along_x.values[k], label=label)
    axes[0].set(xlabel="x / D", ylabel="centre-line u (m/s)", title="developing flow along the duct")
    axes[1].set(xlabel="x / D", ylabel="p (Pa)", title="pressure along the duct")
    axes[0].legend(fontsize=7)
    return fig


def write_table(out: str | Path, case_files: Mapping[str, str | Path],
                references: str | Path | None = None) -> pd.DataFrame:
    """case_table written to ``out`` (CSV), and the flat-inlet solutions its plug cases
    use to ``references`` (.npz; load_references): computed once per pipeline run for the
    page and the landing section (the solutions take ~8 s per Reynolds number)."""
    table = case_table(case_files)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False)
    if references is not None:
        arrays = {}
        plug = table[(table.get("inlet") == "plug") & (table.status == "completed")]
        for k, (scene, reynolds) in enumerate(sorted(set(zip(plug.scene, plug.reynolds)))):
            solution = flat_inlet(scene, reynolds)
            arrays.update({f"{k}_{field.name}": np.asarray(getattr(solution, field.name))
                           for field in dataclasses.fields(solution)})
        np.savez(references, **arrays)
    return table


def load_references(path: str | Path) -> int:
    """Make flat_inlet return the solutions of a write_table file (each keyed by its own
    Reynolds number and geometry); returns how many."""
    with np.load(path) as stored:
        count = len({name.split("_", 1)[0] for name in stored.files})
        for k in range(count):
            fields = {field.name: stored[f"{k}_{field.name}"]
                      for field in dataclasses.fields(entrance_reference.Development)}
            fields.update(developed_centreline=float(fields["developed_centreline"]),
                          reynolds=float(fields["reynolds"]),
                          axisymmetric=bool(fields["axisymmetric"]),
                          iterations=int(fields["iterations"]))
            _STORED[fields["reynolds"], fields["axisymmetric"]] = \
                entrance_reference.Development(**fields)
    return count


def read_table(path: str | Path) -> pd.DataFrame:
    return pd.read_csv(path)


def write_landing_section(out: str | Path, table: pd.DataFrame) -> str:
    from .report import _escape, write_fragment

    text = ("<h2 id='open'>The open duct: inlet and outlet</h2>\n"
            f"<p>{_escape(sentence(table))}</p>\n"
            "<p><a href='open/analysis.html'>Open duct page</a></p>\n")
    return write_fragment(out, text)

