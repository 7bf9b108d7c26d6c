"""How wrong is the thesis's planar model of a round pipe? (studies with ``analysis: scenes``)

The same grid (kernel x resolution x diameter) runs on the planar channel
(scene ``poiseuille``) and the 3D pipe, matched by the particles across the
diameter, and with two drivings (``forcing``): the thesis's body force
F = 2 nu v0 / d^2 in both (the pipe then reaches v0 / 2) and the same steady
centre-line velocity v0. The exact channel and pipe solutions are compared
with each other (what the planar model gets wrong) and each SPH scene with its
own exact solution (how well we compute each). Numbers, sentence and figures.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np
import pandas as pd

from sph.analytic import pipe as exact_pipe
from sph.analytic import poiseuille_velocity

from .tables import load_case

STARTUP_FRACTION = 0.99  # start-up time: the centre-line velocity reaches 99 % of its steady value
SCENES = ("poiseuille", "pipe")


def body_force(scene: str, forcing: str, diameter: float, nu: float, v0: float) -> float:
    """The driving of sph.scenes for that forcing (channel 2 nu v0/d^2, pipe 4 nu v0/R^2)."""
    radius = diameter / 2
    factor = 4.0 if scene == "pipe" and forcing == "v0" else 2.0
    return factor * nu * v0 / radius**2


def exact_centreline(scene: str, t, diameter: float, nu: float, force: float) -> np.ndarray:
    t = np.atleast_1d(np.asarray(t, dtype=float))
    radius = diameter / 2
    if scene == "pipe":
        return np.asarray(exact_pipe.centreline_velocity(t, radius, nu, force), dtype=float)
    return np.array([float(poiseuille_velocity(0.0, x, radius, nu, force)) for x in t])


def steady(scene: str, diameter: float, nu: float, force: float) -> dict:
    """Steady centre-line and mean velocity: channel F d^2/(2 nu), mean 2/3 of it; pipe
    F R^2/(4 nu), mean 1/2 of it."""
    radius = diameter / 2
    centre = force * radius**2 / (4 * nu if scene == "pipe" else 2 * nu)
    return {"centre": centre, "mean": centre * (0.5 if scene == "pipe" else 2.0 / 3.0)}


def startup_time(t: np.ndarray, u: np.ndarray, target: float,
                 fraction: float = STARTUP_FRACTION) -> float:
    """First time u reaches fraction x target (linear interpolation), NaN if never."""
    t, u = np.asarray(t, dtype=float), np.asarray(u, dtype=float)
    level = fraction * target
    above = np.nonzero(u >= level)[0]
    if not len(above):
        return float("nan")
    k = above[0]
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - u[k - 1]) * (t[k] - t[k - 1]) / (u[k] - u[k - 1]))


def exact_startup_time(scene: str, diameter: float, nu: float,
                       fraction: float = STARTUP_FRACTION) -> float:
    """Start-up time of the exact solution (bisection on the centre-line series)."""
    low, high = 0.0, 10.0 * (diameter / 2) ** 2 / nu
    target = steady(scene, diameter, nu, 1.0)["centre"]
    for _ in range(60):
        middle = 0.5 * (low + high)
        if exact_centreline(scene, middle, diameter, nu, 1.0)[0] >= fraction * target:
            high = middle
        else:
            low = middle
    return 0.5 * (low + high)


def centre_series(ds) -> dict:
    """The centre bin's SPH and exact velocity over time (the bin on the pipe axis; for
    the channel the mean of the two bins beside y = 0)."""
    profile, exact = ds["velocity_profile"].values, ds["velocity_profile_exact"].values
    if ds.attrs["scene"] == "pipe":
        centre = [0]
    else:
        bins = profile.shape[1]
        centre = [bins // 2] if bins % 2 else [bins // 2 - 1, bins // 2]
    return {"time": ds["time"].values, "sph": profile[:, centre].mean(axis=1),
            "exact": exact[:, centre].mean(axis=1)}


def case_row(ds, case: str) -> dict:
    attrs = ds.attrs
    scene, diameter, nu = attrs["scene"], float(attrs["diameter"]), float(attrs["viscosity"])
    force = float(attrs["body_force"])
    row = {"case": case, "scene": scene, "kernel": attrs["kernel"],
           "particles_across": int(attrs["particles_across"]), "diameter": diameter,
           "forcing": attrs.get("forcing", "v0"), "status": attrs["status"],
           "body_force": force, "fluid_particles": int(attrs["fluid_particles"]),
           "wall_seconds": float(attrs["wall_seconds"]), "steps": int(attrs["steps"]),
           "pair_interactions_per_step": float(attrs.get("pair_interactions_per_step", np.nan))}
    ideal = steady(scene, diameter, nu, force)
    row.update(steady_centre_exact=ideal["centre"], steady_mean_exact=ideal["mean"],
               startup_time_exact=exact_startup_time(scene, diameter, nu))
    row["startup_nu_t_over_r2_exact"] = row["startup_time_exact"] * nu / (diameter / 2) ** 2
    if attrs["status"] != "completed" or not ds.sizes.get("time", 0):
        return row
    series = centre_series(ds)
    # the centre bin's steady value: its exact final value scaled by how far the exact
    # centre-line velocity still is from steady at the last output
    developed = exact_centreline(scene, series["time"][-1], diameter, nu, force)[0] / ideal["centre"]
    row.update(centre_final=float(series["sph"][-1]), centre_exact_final=float(series["exact"][-1]),
               startup_time=startup_time(series["time"], series["sph"],
                                         series["exact"][-1] / developed),
               error_l2_final=float(ds["error_l2"].values[-1]),
               mean_velocity_final=float(ds["mean_velocity_x"].values[-1]))
    return row


def comparison_table(case_files: Mapping[str, str | Path]) -> pd.DataFrame:
    return pd.DataFrame([case_row(load_case(path), case) for case, path in case_files.items()])


def planar_against_round(diameter: float, nu: float, v0: float) -> pd.DataFrame:
    """Exact channel against exact pipe, for both drivings: steady centre-line and mean
    velocity, and start-up time (the planar model's error, without SPH)."""
    rows = []
    for forcing in ("thesis", "v0"):
        for scene in SCENES:
            force = body_force(scene, forcing, diameter, nu, v0)
            ideal = steady(scene, diameter, nu, force)
            rows.append({"forcing": forcing, "scene": scene, "body_force": force,
                         "steady_centre": ideal["centre"], "steady_mean": ideal["mean"],
                         "startup_time": exact_startup_time(scene, diameter, nu)})
    table = pd.DataFrame(rows)
    for column in ("steady_centre", "steady_mean", "startup_time"):
        channel = table[table.scene == "poiseuille"].set_index("forcing")[column]
        table[f"{column}_pipe_over_channel"] = table[column] / table.forcing.map(channel)
    return table


def cost_table(table: pd.DataFrame) -> pd.DataFrame:
    """What the 3D pipe costs against the channel at the same resolution (v0 forcing):
    particles, pair interactions per step, wall time and error of both."""
    same = table[(table.forcing == "v0") & (table.status == "completed")]
    keys = ["kernel", "particles_across", "diameter"]
    channel = same[same.scene == "poiseuille"].set_index(keys)
    pipe = same[same.scene == "pipe"].set_index(keys)
    joined = channel.add_suffix("_channel").join(pipe.add_suffix("_pipe"), how="inner")
    columns = ["fluid_particles", "pair_interactions_per_step", "wall_seconds", "error_l2_final"]
    out = joined[[f"{c}_{s}" for c in columns for s in ("channel", "pipe")]].copy()
    out["wall_seconds_ratio"] = out["wall_seconds_pipe"] / out["wall_seconds_channel"]
    return out.reset_index()


def sentence(table: pd.DataFrame, exact: pd.DataFrame) -> str:
    """What the planar model gets wrong, and how close each SPH scene is to its series."""
    thesis = exact[(exact.forcing == "thesis") & (exact.scene == "pipe")].iloc[0]
    same_v0 = exact[(exact.forcing == "v0") & (exact.scene == "pipe")].iloc[0]
    text = (f"At the thesis's driving (the same body force) the round pipe reaches "
            f"{thesis.steady_centre_pipe_over_channel:.2f} of the planar channel's steady "
            f"centre-line velocity and {thesis.steady_mean_pipe_over_channel:.3f} of its mean "
            f"velocity, and it starts up {1 / thesis.startup_time_pipe_over_channel:.2f} times "
            f"faster (99 % of the steady centre-line velocity after "
            f"{thesis.startup_time:.3g} s against "
            f"{thesis.startup_time / thesis.startup_time_pipe_over_channel:.3g} s). At the same "
            f"centre-line velocity both profiles are the same parabola in r/R and y/d, but the "
            f"pipe carries {same_v0.steady_mean_pipe_over_channel:.2f} of the channel's mean "
            f"velocity, so the planar model overstates the flux per unit area by "
            f"{100 * (1 / same_v0.steady_mean_pipe_over_channel - 1):.0f} %.")
    done = table[table.status == "completed"]
    for scene, name in (("pipe", "Bessel"), ("poiseuille", "Fourier")):
        part = done[done.scene == scene]
        if len(part):
            finest = part[part.particles_across == part.particles_across.max()]
            text += (f" The SPH {scene} follows its {name} series within "
                     f"{100 * finest.error_l2_final.max():.2g} % (relative L2, final, "
                     f"{int(finest.particles_across.iloc[0])} across; "
                     f"{100 * part.error_l2_final.max():.2g} % at worst).")
    if done.startup_time.notna().any():
        relative = (done.startup_time / done.startup_time_exact - 1).abs().max()
        text += f" Its start-up times are within {100 * relative:.2g} % of the exact ones."
    return text


# --------------------------------------------------------------------------- figures
def profile_figure(case_files: Mapping[str, str | Path], table: pd.DataFrame):
    """Steady profiles of the finest matched pair (v0 forcing): u / u_centre against
    y/d (channel) and r/R (pipe), SPH markers and exact lines."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    chosen = _finest(table[table.forcing == "v0"])
    for (scene, part), marker in zip(chosen.groupby("scene"), "os"):
        ds = load_case(case_files[part.case.iloc[0]])
        coordinate = ds["velocity_profile"].dims[-1]
        x = ds[coordinate].values / (float(ds.attrs["diameter"]) / 2)
        centre = float(part.steady_centre_exact.iloc[0])
        exact = ds["velocity_profile_exact"].values[-1] / centre
        numeric = ds["velocity_profile"].values[-1] / centre
        if coordinate == "r":  # mirrored, to lie over the channel's -d..d
            x = np.concatenate([-x[::-1], x])
            exact = np.concatenate([exact[::-1], exact])
            numeric = np.concatenate([numeric[::-1], numeric])
        ax.plot(x, exact, "-" if scene == "pipe" else "--", lw=1.2,
                label=f"{scene}: exact ({coordinate})")
        ax.plot(x, numeric, marker, ms=4, mfc="none", label=f"{scene}: SPH")
    ax.set(xlabel="y / d (channel), r / R (pipe)", ylabel="u / steady centre-line u",
           title="Final profile shape, same v0")
    ax.legend(fontsize=8)
    return fig


def centreline_figure(case_files: Mapping[str, str | Path], table: pd.DataFrame):
    """Centre-line velocity against time of the finest matched pairs, both drivings:
    SPH (markers) and the exact series (lines), normalised by v0."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained", sharey=True)
    for ax, forcing in zip(axes, ("thesis", "v0")):
        for _, row in _finest(table[table.forcing == forcing]).iterrows():
            ds = load_case(case_files[row.case])
            series = centre_series(ds)
            v0, nu = float(ds.attrs["v0"]), float(ds.attrs["viscosity"])
            t = np.linspace(0, series["time"][-1], 200)
            exact = exact_centreline(row.scene, t, row.diameter, nu, row.body_force)
            line, = ax.plot(t, exact / v0, "-", lw=1.2, label=f"{row.scene}: exact")
            # the centre bin's SPH mean, carried to the axis by the exact axis/bin ratio
            axis = exact_centreline(row.scene, series["time"], row.diameter, nu, row.body_force)
            with np.errstate(invalid="ignore", divide="ignore"):
                numeric = series["sph"] * axis / series["exact"]
            ax.plot(series["time"][::3], numeric[::3] / v0, "o", ms=3, mfc="none",
                    color=line.get_color(), label=f"{row.scene}: SPH")
        ax.set(xlabel="t [s]", title="same body force (thesis)" if forcing == "thesis"
               else "same centre-line velocity v0")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("centre-line u / v0")
    return fig


def _finest(table: pd.DataFrame) -> pd.DataFrame:
    """Rows of the finest resolution and smallest diameter, one per scene, first kernel."""
    done = table[table.status == "completed"]
    if done.empty:
        return done
    done = done[done.particles_across == done.particles_across.max()]
    done = done[done.diameter == done.diameter.min()]
    return done[done.kernel == sorted(done.kernel)[0]].drop_duplicates("scene")


def write_landing_section(out: str | Path, case_files: Mapping[str, str | Path]) -> str:
    """HTML fragment for the landing page: the sentence and a link to the page."""
    from .report import _escape, write_fragment

    table = comparison_table(case_files)
    attrs = load_case(next(iter(case_files.values()))).attrs
    exact = planar_against_round(table.iloc[0].diameter, float(attrs["viscosity"]),
                                 float(attrs["v0"]))
    text = ("<h2 id='channel-pipe'>Planar channel against round pipe</h2>\n"
            f"<p>{_escape(sentence(table, exact))}</p>\n"
            "<p><a href='channel_pipe/analysis.html'>Channel against pipe page</a></p>\n")
    return write_fragment(out, text)

