"""Measurements at output times: the errors against the scene's exact solution, the
binned velocity profile along the scene's profile coordinate and the scene's own
extra quantities."""
from __future__ import annotations

import numpy as np


def measure(system, scene, t: float) -> dict:
    """One output record.

    error_l2: ||v - v_exact|| / ||v_exact|| over fluid particles (primary metric), or over
    the scene's ``error_norm`` where it has one (a flow that reverses: sph.scenes.pulsation);
    error_max: max |v - v_exact| / reference speed;
    max_mach_number: the largest fluid particle speed / c0 (weakly compressible: << 1);
    closest_pair_spacing: the distance of the closest two fluid particles / dx (about 1 on
    a lattice; a clump, e.g. the pairing instability, takes it far below: sph.solver),
    with open ends over the particles between the inlet and outlet planes;
    error_thesis: mean over profile bins of |u_bin - u_exact,bin| / |u_exact,bin| (the
    thesis's section measurement, over the whole periodic segment since the flow is
    uniform along it). Each bin's exact value is the exact velocity averaged over the
    same particles. Without an exact solution the errors are NaN (the file says why).
    """
    n = system.n_fluid
    pos, vel, mass = system.pos[:n], system.vel[:n], system.mass[:n]
    lines = {}
    nearest = system.nearest_fluid_distances()
    if scene.open_ends is not None:  # the counts, and lines along the duct over its fluid
        lines = _open_measures(system, scene)
        fluid = scene.open_ends.kind == 0
        nearest = nearest[fluid]  # the buffers' crowding is the open ends' own (sph.open_ends)
        if scene.measured is not None:
            fluid &= scene.measured(pos)
        pos, vel, mass = pos[fluid], vel[fluid], mass[fluid]
    record = {"time": t, "mean_velocity_x": float(np.sum(mass * vel[:, 0]) / np.sum(mass)),
              "max_density_deviation": float(np.abs(system.rho[:n] / system.rho0 - 1).max()),
              "max_mach_number": float(np.sqrt(np.sum(vel**2, axis=1)).max() / system.c0),
              "closest_pair_spacing": float(nearest.min(initial=np.inf)) / system.dx}
    if scene.exact_velocity is None:
        exact = np.full_like(vel, np.nan)
        record.update(error_l2=np.nan, error_max=np.nan)
    else:
        exact = scene.exact_velocity(pos, t)
        deviation2 = np.sum((vel - exact) ** 2, axis=1)
        norm = np.sqrt(np.sum(exact**2)) if scene.error_norm is None else scene.error_norm(pos, t)
        record["error_l2"] = float(np.sqrt(deviation2.sum()) / norm) if norm > 0 else np.nan
        record["error_max"] = float(np.sqrt(deviation2.max()) / scene.reference_speed)
    record["error_thesis"] = np.nan
    if scene.profile is not None:
        record.update(_profile(scene.profile, pos, vel, exact))
    if scene.extra_measures is not None:
        record.update(scene.extra_measures(pos, vel, mass, t))
    if scene.rate_measures is not None:  # from the accelerations of the step's force pass
        record.update(scene.rate_measures(pos, vel, mass, system.acceleration(), t))
    record.update(lines)
    return record


def _open_measures(system, scene) -> dict:
    """Particle counts and mass balance (sph.open_ends), the flow rate through the middle
    of the duct (its area x the mass flux / rho0 over a slab two spacings thick, per volume
    sum m / rho of its particles: exact for a weakly compressible flow, whose mass flux is
    the same all along, and for any particle volumes), the mean
    pressure of the fluid next to each plane, and along the duct the centre-line speed and
    the mean pressure per bin."""
    ends = scene.open_ends
    n = system.n_fluid
    pos, vel, mass, pressure = system.pos[:n], system.vel[:n], system.mass[:n], system.p[:n]
    record = ends.record(system)
    fluid = ends.kind == 0
    x = pos[:, 0]
    dx = scene.sizes["dx"]
    middle = fluid & (np.abs(x - 0.5 * (ends.x_in + ends.x_out)) <= dx)
    rho = system.rho[:n]
    volume = np.sum(mass[middle] / rho[middle])
    record["flow_rate"] = float(ends.area * np.sum(mass[middle] * vel[middle, 0])
                                / (system.rho0 * volume)) if volume > 0 else np.nan
    for name, plane, side in (("pressure_at_inlet", ends.x_in, 1), ("pressure_at_outlet", ends.x_out, -1)):
        near = fluid & (side * (x - plane) >= 0) & (side * (x - plane) <= ends.slab)
        record[name] = float(pressure[near].mean()) if near.any() else np.nan
    edges = scene.axial.edges
    bins = len(edges) - 1
    which = np.searchsorted(edges, x, side="right") - 1
    inside = fluid & (which >= 0) & (which < bins)
    distance = ends.transverse(pos)
    axis = inside & (np.abs(distance) < scene.centreline_halfwidth)

    def mean(values, mask):
        count = np.bincount(which[mask], minlength=bins)
        total = np.bincount(which[mask], values[mask], minlength=bins)
        return np.divide(total, count, out=np.full(bins, np.nan), where=count > 0)

    record["centreline_along_x"] = mean(vel[:, 0], axis)
    radius = scene.profile.edges[-1]
    record["development_along_x"] = development_ratio(
        which, bins, distance, vel[:, 0], mass / rho, radius, inside, axis)
    offset = distance[axis]
    record["centreline_offset2"] = float(np.mean(offset**2)) if offset.size else np.nan
    record["pressure_along_x"] = mean(pressure, inside)
    record["axial_centres"] = 0.5 * (edges[1:] + edges[:-1])
    return record


def development_ratio(which, bins, r, u, volume, radius, inside, axis) -> np.ndarray:
    """Per bin along the duct: the centre-line speed over the centre-line speed the bin's
    own flux would have developed (1 - r^2 / R^2 at the same particles, volume-weighted).

    Exactly 1 for a developed profile at any particle positions and any bulk speed. That
    makes it the weakly compressible form of Durst et al.'s criterion: the bulk speed
    varies along the duct with the density, and a sound wave moves the whole section,
    which a centre line against one flow rate reads as development (measured, channel
    Re 50, 20 across: 0.7 % density change inlet to outlet, 1.8 % in the sound waves).
    """
    shape = 1 - (r / radius) ** 2
    flux = np.bincount(which[inside], volume[inside] * u[inside], minlength=bins)
    weight = np.bincount(which[inside], volume[inside] * shape[inside], minlength=bins)
    count = np.bincount(which[axis], minlength=bins)
    centre = np.bincount(which[axis], u[axis], minlength=bins)
    centre_shape = np.bincount(which[axis], shape[axis], minlength=bins)
    developed = np.divide(flux * centre_shape, weight * np.maximum(count, 1),
                          out=np.full(bins, np.nan), where=(weight > 0) & (count > 0))
    return np.divide(centre / np.maximum(count, 1), developed, out=np.full(bins, np.nan),
                     where=np.isfinite(developed) & (developed != 0))


def _profile(profile, pos, vel, exact) -> dict:
    edges = profile.edges
    coordinate = profile.coordinate(pos)
    which = np.clip(np.searchsorted(edges, coordinate, side="right") - 1, 0, len(edges) - 2)
    count = np.bincount(which, minlength=len(edges) - 1).astype(float)
    component = profile.component
    with np.errstate(invalid="ignore", divide="ignore"):
        values = np.bincount(which, vel[:, component], minlength=len(edges) - 1) / count
        values_exact = np.bincount(which, exact[:, component], minlength=len(edges) - 1) / count
        relative = np.abs(values - values_exact) / np.abs(values_exact)
    relative = relative[np.isfinite(relative)]
    return dict(error_thesis=float(relative.mean()) if relative.size else np.nan,
                velocity_profile=values, velocity_profile_exact=values_exact)
