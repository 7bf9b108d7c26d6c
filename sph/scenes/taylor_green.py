"""Scene ``taylor_green``: the decaying 2D Taylor-Green vortex in a periodic box.

Box of side L = ``diameter``, periodic in x and y, no walls and no body force.
u = -v0 cos(2 pi x/L) sin(2 pi y/L), v = v0 sin(2 pi x/L) cos(2 pi y/L) at t = 0
with the matching pressure; the exact field decays as exp(-8 pi^2 nu t / L^2)
(Taylor & Green 1937; sph.analytic.taylor_green). Particles leave any lattice
within one eddy turnover, which makes this the disordered-flow benchmark.
"""
from __future__ import annotations

import numpy as np

from ..params import ParameterError
from . import Scene, layout

EXACT_SOURCE = "Taylor & Green 1937 (2D decaying vortex)"
IGNORED = {  # parameter -> what the vortex has instead (sph.scenes.geometry)
    "walls": "its box is periodic in x and y, without walls",
    "wall_velocity": "it has no walls",
    "wall_layers": "it has no walls",
    "length_ratio": "its box is diameter x diameter",
    "forcing": "it has no body force",
    "profile_bins": "it bins no profile; error_decay and error_l1_speed measure the field",
    **{name: "it is not driven: the vortex decays freely" for name in
       ("womersley", "pulse_amplitude", "pulse_mean", "pulse_harmonics")},
}
LAYOUTS = ("lattice", "random")  # it builds no box layout
PARALLEL_FLOW = False  # its particles leave any lattice (sph.scheme)
VISCOUS_DECAY = 8 * np.pi**2  # its decay rate x L^2/nu (sph.viscous)


def geometry(p: dict) -> dict:
    if p["body_force"] not in (None, 0.0):
        raise ParameterError("body_force", p["body_force"], "null or 0 for scene taylor_green")
    g = layout.spacing(dict(p, length_ratio=1.0), p["diameter"])
    across, dx = g["particles_across"], g["dx"]
    shortest = int(2 * layout.search_radius(p, g) / dx) + 1
    if across < shortest:
        raise ParameterError("particles_across", across,
                             f">= {shortest} for this kernel (the periodic box must be wider "
                             "than twice the neighbour search radius)")
    side = across * dx
    g.update(dim=2, particles_along=across, segment_length=side, wall_layers=0,
             fluid_particles=across * across, wall_particles=0, periods=(side, side),
             body_force=(0.0, 0.0), reference_speed=p["v0"], initial_pressure=True)
    g["neighbours_estimate"] = layout.neighbours_estimate(g, 2)
    return g


def build(p: dict) -> Scene:
    from ..analytic import taylor_green as exact_solution

    g = geometry(p)
    dx, side, nu, v0 = g["dx"], g["segment_length"], p["viscosity"], p["v0"]
    across = g["particles_across"]
    if p["layout"] == "random":
        rng = np.random.default_rng(p["seed"])
        fluid = rng.uniform(0, side, (across * across, 2))
    else:
        fluid = layout.lattice((across, across), dx, (0.0, 0.0))
    fluid = layout.wrap(layout.jitter(p, fluid, dx), g["periods"])
    mass = layout.masses(p, np.full(len(fluid), side * side / len(fluid)), dx, g["h"], 2)

    def exact(pos, t):
        return np.column_stack(exact_solution.velocity(pos[:, 0], pos[:, 1], t, side, nu, v0))

    start = exact(fluid, 0.0)
    # the kinetic energy the run starts from: after a relaxation and with the consistent
    # masses, not that of the layout as built (sph.solver.run calls started)
    energy0 = [float(np.sum(mass * np.sum(start**2, axis=1)))]

    def started(pos, vel, mass_):
        energy0[0] = float(np.sum(mass_ * np.sum(vel**2, axis=1)))

    def decay(pos, vel, mass_, t):
        expected = exact(pos, t)
        speed, speed_exact = np.linalg.norm(vel, axis=1), np.linalg.norm(expected, axis=1)
        ratio = float(np.sum(mass_ * np.sum(vel**2, axis=1))) / energy0[0]
        return {"error_l1_speed": float(np.mean(np.abs(speed - speed_exact)) / np.mean(speed_exact)),
                "error_decay": abs(ratio / exact_solution.kinetic_energy_ratio(t, side, nu) - 1.0),
                "kinetic_energy_ratio": ratio}

    return Scene(
        "taylor_green", g["periods"], fluid_position=fluid, fluid_mass=mass, **layout.no_wall(2),
        body_force=g["body_force"], reference_speed=v0, exact_velocity=exact,
        exact_source=EXACT_SOURCE, profile=None, escaped=None,
        sizes={key: g[key] for key in ("dx", "h", "support_radius", "particles_across",
                                       "particles_along", "segment_length", "wall_layers")},
        initial_velocity=start,
        initial_fields=lambda pos: (exact(pos, 0.0), exact_solution.pressure(
            pos[:, 0], pos[:, 1], 0.0, side, nu, v0, p["density"])),
        initial_pressure=exact_solution.pressure(fluid[:, 0], fluid[:, 1], 0.0, side, nu, v0,
                                                 p["density"]),
        extra_measures=decay, started=started,
        extra_variables={
            "error_l1_speed": ("1", "mean | |v| - |v_exact| | / mean |v_exact|"),
            "error_decay": ("1", "relative error of the kinetic energy decay"),
            "kinetic_energy_ratio": ("1", "kinetic energy / initial kinetic energy")})
