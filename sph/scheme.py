"""The numerical scheme of a case: every automatic choice, one rule each.

A scene declares physics only: walls or not (its wall particles), whether its flow is
parallel to the walls (``PARALLEL_FLOW``: particles then move on straight lines and a
lattice stays a lattice, its rows sliding), and an initial pressure field. The rules
below turn that, the layout and the resolution into the scheme, the same in every scene;
none looks at t_end, the output interval or the scene's name, so a run to t1 is the start
of the same case run to t2.

* disordered particles: a random layout, a jitter, or a flow that is not parallel to
  walls (its particles leave any lattice within a turnover);
* smoothing length: the kernel's lattice h/dx, or its wider disordered h/dx for
  disordered particles (sph.kernels): a zeroth-order-consistent pressure gradient needs
  more neighbours off a lattice;
* shifting: on for disordered particles, with the diffusivity K = A h U within its
  explicit stability limit; A = 4 (Sun et al. 2017) in a walled flow, 16 in a flow
  without walls; a continuity density's mean follows the kernel sums' where walls or open
  ends bound the fluid and is kept in a fully periodic one (sph.regularisation);
  relaxation before t = 0: for a disordered start;
* density: the continuity equation, with delta-SPH diffusion, for disordered particles
  (their kernel sum carries the disorder as pressure noise, rho c0^2 dC, which nothing
  damps at a high cell Reynolds number c0 h / nu), for shifted particles (the shift moves
  volume: their kernel sum turns each move into pressure; measured, shifting on a lattice,
  10 across, Re 10, error_l2 at t = 0.1 s with summation / continuity: channel 18.8 /
  0.39 %, pipe 7.8 / 0.53 %) and where the scene starts from a pressure field (the kernel
  sum of the positions cannot hold it); summation else;
* walls: rows slide along them in every walled flow, so a walled flow gets the tensor
  form of the Laplacian correction (2D) and the kernel's background pressure;
* the viscous smoothing correction L_h - c L_h^2 (fluid pairs only, faded out within a
  support of a wall, where their sum is one-sided: equations.wall_taper): in every flow (it was
  on for the vortex only). Its step is the explicit viscous limit over 1 + c / (f_k 0.125
  h^2), the growth of the operator's spectral radius at the kernel's default dt_factor f_k
  (sph.integrator.viscous_stiffening; without it cubic and Wendland diverge at their
  default dt_factor in the channel at Re 1). Measured on walled flows, off -> on, the
  largest error_l2 over the last third of the run: Womersley
  pure oscillation (alpha 4, 20 across) pipe 0.65 -> 0.30 %, channel 0.26 -> 0.16 %; channel
  alpha 10, 40 across, 0.26 -> 0.16 %; the thesis's default case 0.0073 -> 0.0016 %; pipe
  Re 10 (10 across) 0.096 -> 0.089 %; Couette Re 100 0.113 -> 0.104 %; steady and slow flows
  unchanged (L_h^2 of a parabola is 0). Its price: 1.6-1.8x the explicit steps where the
  viscous limit binds, +15-30 % rkl2 stages, and a coarser wall stress at 10 across in the
  oscillating channel (delta = 1.8 dx: -0.035 -> -1.09 %; at 20 across 0.25 -> 0.02 %);
* a flow driven by a pressure difference (the scene declares its ``pressure_scale``: an
  open duct) gets the pressure gradient renormalised by the lattice's first moment, 1 / M
  (sph.kernels.Kernel.lattice_gradient_moment; a scalar Bonet & Lok 1999 correction): the
  SPH gradient of its linear pressure is M times the exact one, and M != 1 is an error
  that does not fall with resolution (quintic at h = 0.8 dx, 2D: 1.3 % of the flow rate);
  a body-force-driven flow has no such gradient.
"""
from __future__ import annotations

from . import kernels, scenes
from .params import ParameterError

#: largest shift per step, K dt / h^2, that the shift's explicit step keeps stable
SHIFT_STABILITY = 1.2
#: A of the shift diffusivity K = A h U (U the reference speed) in a walled flow: Sun et
#: al. 2017's CFL Ma (2h)^2. The channel at Re 100 from a random layout (20 across, 0.5 s,
#: continuity density) gives 0.065 % at 4, 0.13 % at 8 and diverges at 16; at low Re
#: 0.019 % at 4 and 0.030 % at 16
SHIFT_COEFFICIENT_WALLED = 4.0
#: A without walls: the Taylor-Green vortex at Re 100 (50 across, t v0/L = 2) gives
#: 0.80 % at 8 and 0.15 % at 16; at 16 a step removes the finest disorder (K dt ~ h^2 at
#: the default sound-speed step)
SHIFT_COEFFICIENT = 16.0


def smoothing_correction(p: dict) -> bool:
    """The viscous smoothing correction: in every flow unless switched off (the time step
    needs it before the rest of the scheme: sph.solver)."""
    return p["smoothing_correction"] != "none"


def disordered(p: dict) -> bool:
    """Whether the particles are, or will be, off any lattice."""
    scene = scenes.module(p["scene"])
    parallel = (scene.parallel_flow(p) if hasattr(scene, "parallel_flow")
                else getattr(scene, "PARALLEL_FLOW", False))
    return p["layout"] == "random" or p["jitter"] > 0 or not parallel


def h_over_dx(p: dict, dim: int) -> float:
    """The smoothing length / spacing: the parameter, or the kernel's default for the
    particles' order."""
    if p["h_over_dx"] is not None:
        return p["h_over_dx"]
    return kernels.get(p["kernel"]).default_h_over_dx(dim, disordered(p))


def resolve(p: dict, g: dict, kernel: kernels.Kernel, dt: float) -> dict:
    """What every auto setting resolves to (see the module docstring), for the case's
    parameters ``p``, its geometry ``g`` and its step ``dt``."""
    walled = g["wall_particles"] > 0
    disorder = disordered(p)
    start_disordered = p["layout"] == "random" or p["jitter"] > 0

    def chosen(name, rule):
        return p[name] == "on" or (p[name] == "auto" and rule)

    shifting = chosen("shifting", disorder)
    density_method = p["density_method"]
    if density_method == "auto":
        density_method = ("continuity" if shifting or disorder or g.get("initial_pressure")
                          else "summation")
    continuity = density_method == "continuity"
    delta = p["density_diffusion"]
    if delta is None:
        delta = 0.1 if continuity else 0.0
    antuono = p["density_diffusion_form"] == "antuono"
    diffusivity = 0.0
    coefficient = p["shifting_coefficient"]
    if coefficient is None:
        coefficient = SHIFT_COEFFICIENT_WALLED if walled else SHIFT_COEFFICIENT
    if shifting:
        diffusivity = min(coefficient * g["h"] * g["reference_speed"],
                          SHIFT_STABILITY * g["h"] ** 2 / dt)
    factor = p["background_pressure"]
    if factor is None:
        factor = kernel.default_background_pressure(g["dim"]) if walled else 0.0
    form = p["laplacian_correction_form"]
    if form == "tensor" and g["dim"] != 2:
        raise ParameterError("laplacian_correction_form", form,
                             f"trace or auto in {g['dim']}D (the tensor form is 2D only)")
    tensor = p["laplacian_correction"] and (
        form == "tensor" or (form == "auto" and walled and g["dim"] == 2))
    return dict(density_method=density_method,
                density_diffusion_delta=delta if continuity else 0.0,
                density_diffusion_antuono=continuity and delta > 0 and antuono,
                shifting_on=shifting, shift_diffusivity=diffusivity,
                shifting_coefficient=coefficient,
                relaxation_on=chosen("relaxation", start_disordered),
                smoothing_correction_on=smoothing_correction(p),
                background_pressure_pa=factor * p["density"] * g["reference_speed"] ** 2,
                pressure_gradient_scale=(
                    1.0 / kernel.lattice_gradient_moment(g["h"] / g["dx"], g["dim"])
                    if g.get("pressure_scale", 0.0) > 0 else 1.0),
                background_pressure_factor=factor, tensor_correction_on=tensor,
                particles_disordered=disorder)

