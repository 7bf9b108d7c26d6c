"""Invariants of the regularisation remedies (sph.regularisation): shifting, density
diffusion and the initial relaxation. Each vanishes on a uniform lattice at rest, conserves
what it claims to, and never moves a particle across a wall."""
import numpy as np
import pytest

import sph
from sph import equations, kernels, regularisation, solver
from sph.equations import kernel_norm

CHANNEL = dict(kernel="quintic", particles_across=12, length_ratio=0, t_end=0.01,
               output_interval=0.01)
BOX = dict(scene="taylor_green", kernel="quintic", particles_across=16, v0=1e-3,
           diameter=0.1, t_end=1.0, output_interval=1.0)


def system_of(params, relax=False):
    info = solver.plan(params)
    system, scene = solver.build_system(info)
    if relax:
        solver.relax(system, scene, info["params"], info)
    solver.start(system, scene_density=scene.initial_pressure is not None)
    return system, scene, info


def displacement(system, coefficient, gradients=False, cap=None):
    """(dr, du, drho) of one shift: with ``gradients`` as the run computes it (shift_sums,
    then shift_velocity over one unit of time), otherwise as the relaxation does (dr only)."""
    n = system.n_fluid
    dr, du, drho = np.zeros((n, system.dim)), np.zeros((n, system.dim)), np.zeros(n)
    cap = cap if cap is not None else 0.05 * system.dx
    if gradients:
        sums = np.zeros((n, regularisation.shift_sum_columns(system.dim)))
        regularisation.shift_sums(system.particles(), system.pairs(), system.smoothing(),
                                  system.w_dx, sums)
        regularisation.shift_velocity(system.particles(), system.pairs(), system.walls(),
                                      system.periods, sums, coefficient, cap, 1.0, dr, du,
                                      drho)
    else:
        regularisation.shift_displacement(
            system.particles(), system.pairs(), system.walls(), system.smoothing(),
            coefficient, regularisation.kernel_at_spacing(system, system.dx), cap, 0.0, dr)
    return dr, du, drho


@pytest.mark.parametrize("params", [CHANNEL, dict(CHANNEL, walls=False), BOX])
def test_shifting_vanishes_on_a_lattice_at_rest(params):
    system, _, _ = system_of(params)
    system.vforce[:] = 0.0
    system.rho[: system.n_fluid] = system.rho0  # at rest (the vortex's start has a pressure)
    dr, du, _ = displacement(system, system.h**2, gradients=True)
    assert np.abs(dr).max() < 1e-12 * system.dx
    assert np.abs(du).max() == 0.0
    dr, _, _ = displacement(system, system.h**2)  # the relaxation's
    assert np.abs(dr).max() < 1e-12 * system.dx


def test_shifting_taylor_correction_is_exact_for_a_uniform_velocity():
    system, _, _ = system_of(dict(CHANNEL, jitter=0.2, relaxation="none", walls=False))
    system.vforce[:] = [3.0, -1.0]
    _, du, _ = displacement(system, system.h**2, gradients=True)
    assert np.abs(du).max() < 1e-12


def test_shifting_moves_a_disordered_layout_towards_uniform():
    # the lattice's h (the operator's effect per step, not the disordered default)
    system, _, _ = system_of(dict(CHANNEL, jitter=0.3, relaxation="none", walls=False,
                                  h_over_dx=0.8))
    volume = system.dx**2
    lattice = regularisation._lattice_sum(system, system.dx)
    before = regularisation._concentration_residual(system, volume, lattice)
    for _ in range(20):
        dr, _, _ = displacement(system, 0.25 * system.h**2)
        regularisation.apply_shift(system.pos, dr, system.n_fluid, system.periods,
                                   system.nlist.reference)
        system.update_neighbours()
    after = regularisation._concentration_residual(system, volume, lattice)
    assert after < 0.5 * before, (before, after)


def test_shifting_never_moves_a_particle_across_a_wall():
    """A particle put almost onto the wall, pushed with a huge coefficient at the largest cap
    the Verlet list allows (half the skin; the run uses 0.05 dx, the relaxation 0.1 dx),
    keeps at least half its distance to the wall surface; no particle leaves the channel."""
    system, _, _ = system_of(dict(CHANNEL, jitter=0.3, relaxation="none"))
    d = 0.5e-3
    n = system.n_fluid
    near = int(np.argmax(system.pos[:n, 1]))
    system.pos[near, 1] = d - 1e-3 * system.dx
    system.update_neighbours()
    gap = d - np.abs(system.pos[:n, 1])
    for _ in range(5):
        dr, _, _ = displacement(system, 1e3 * system.h**2, cap=0.5 * system.skin)
        regularisation.apply_shift(system.pos, dr, n, system.periods, system.nlist.reference)
        system.update_neighbours()
        new_gap = d - np.abs(system.pos[:n, 1])
        assert np.all(new_gap >= 0.5 * gap - 1e-15)
        gap = new_gap
    assert np.all(np.abs(system.pos[:n, 1]) < d)


def test_shifting_run_conserves_mass_and_keeps_particles_inside():
    ds = sph.run(dict(CHANNEL, jitter=0.3, v0=0.1, t_end=0.002, output_interval=0.001))
    assert ds.attrs["status"] == "completed"
    assert ds.attrs["shifting_applied"] != "none"
    system, _, _ = system_of(dict(CHANNEL, jitter=0.3, v0=0.1))
    mass = system.mass.sum()
    for _ in range(50):
        system.step(solver.plan(dict(CHANNEL, v0=0.1))["dt"])
    assert system.mass.sum() == mass
    assert np.all(np.abs(system.pos[: system.n_fluid, 1]) < 0.5e-3)
    assert system.calls["shift"] == 50


def test_shift_sums_last_column_is_the_kernel_sum_with_self_and_walls():
    """shift_sums' last column is sum_b m_b W_ab over every neighbour (fluid and wall) plus
    the particle's own m_a W(0), computed pair by pair here, for unequal masses, in 2D and
    3D, with walls."""
    for params in (dict(CHANNEL, jitter=0.3, relaxation="none"),
                   dict(scene="pipe", kernel="wendland", particles_across=6, t_end=0.01,
                        output_interval=0.01, jitter=0.2, relaxation="none")):
        system, _, _ = system_of(params)
        n, dim = system.n_fluid, system.dim
        system.mass[:n] *= 1.0 + 0.1 * np.random.default_rng(1).random(n)
        sums = np.zeros((n, regularisation.shift_sum_columns(dim)))
        regularisation.shift_sums(system.particles(), system.pairs(), system.smoothing(),
                                  system.w_dx, sums)
        smoothing, pairs = system.smoothing(), system.pairs()
        periods = np.asarray(smoothing.periods)
        span = np.where(periods > 0, periods, 1.0)
        norm = kernel_norm(smoothing.sigma, smoothing.h, smoothing.periods)
        support = smoothing.support
        expected = np.empty(n)
        for a in range(n):
            b = pairs.neighbours[pairs.offsets[a]:pairs.offsets[a + 1]]
            r = system.pos[a] - system.pos[b]
            r -= np.where(periods > 0, periods * np.round(r / span), 0.0)
            q = np.sqrt((r * r).sum(axis=1)) / smoothing.h
            w = np.array([kernels.shape(smoothing.code, x) if x < support else 0.0 for x in q])
            expected[a] = norm * (system.mass[a] * kernels.shape(smoothing.code, 0.0)
                                  + (system.mass[b] * w).sum())
        assert np.allclose(sums[:, -1], expected, rtol=1e-12, atol=0.0)


def label_over_kernel_sum(system):
    """Mean continuity density over the mean kernel sum of the same positions (fluid
    only, sph.equations.summation_density), the system's state left as it was."""
    n = system.n_fluid
    label = system.rho[:n].copy()
    saved = system.p.copy(), system.inv_rho.copy(), system.p_over_rho2.copy()
    equations.summation_density(system.particles(), system.pairs(), system.smoothing(),
                                system.eos())
    kernel_sum = system.rho[:n].mean()
    system.rho[:n] = label
    system.p[:], system.inv_rho[:], system.p_over_rho2[:] = saved
    return label.mean() / kernel_sum


def test_shifted_continuity_density_of_a_walled_flow_keeps_the_kernel_sums_mean():
    """Where walls bound the fluid, the mean of a shifted run's continuity density follows
    the mean of the kernel sum of the same positions (System.keep_continuity_mean). The
    channel at Re 100 from a random layout, 12 across, 3000 steps (0.22 s): the change of
    their ratio was +8.3 % without it (at 40 across the run was stopped at a density
    deviation of 0.1, t = 0.40 s), 1.5e-5 with it. A net rate of the shift added instead
    (sum_b m_b (dv_a - dv_b) . grad W_ab, summed) mended the channel but drove the Wendland
    vortex's mean 11 % down: its shift, at the stability cap, is too large a step for a
    rate. 1e-3 is a tenth of the density deviation a weakly compressible run allows
    (Ma^2 = 0.01)."""
    info = solver.plan(dict(CHANNEL, layout="random", v0=0.1, t_end=1.0, output_interval=1.0))
    system, scene = solver.build_system(info)
    solver.relax(system, scene, info["params"], info)
    solver.start(system, scene_density=scene.initial_pressure is not None)
    assert info["shifting_on"] and info["density_method"] == "continuity"
    start = label_over_kernel_sum(system)
    for _ in range(3000):
        system.step(info["dt"])
    assert abs(label_over_kernel_sum(system) / start - 1.0) < 1e-3


def test_shift_of_a_periodic_fluid_leaves_the_continuity_density_mean_unchanged():
    """In a fully periodic fluid (the Wendland vortex, 16 across, after 60 steps of
    disorder) the shift's Taylor step moves each continuity density but not their mean
    (System.keep_continuity_mean): the continuity rate conserves it, and the kernel sums'
    mean would move with the disorder alone (25 across: error_l2 2.9 % with it, 1.96 %
    with this rule). The Taylor step's own mean is checked to be far above round-off, so the test
    sees the rule."""
    system, _, info = system_of(dict(BOX, kernel="wendland", t_end=100.0,
                                     output_interval=100.0))
    assert info["shifting_on"] and info["density_method"] == "continuity"
    assert system.n_total == system.n_fluid and system.open_ends is None
    dt = info["dt"]
    for _ in range(60):
        system.step(dt)
    n = system.n_fluid
    before = system.rho[:n].copy()
    system.shift_particles(dt)
    taylor_mean = dt * system.shift_drho[:n].mean()
    assert abs(taylor_mean) > 1e-9 * before.mean()  # measured 2.9e-7
    assert system.rho[:n].mean() == pytest.approx(before.mean(), rel=1e-14)


def diffusion_rate(system, delta=0.1, antuono=False):
    """The density-diffusion rate of the fluid at rest (so the continuity term is zero),
    from the force pass that computes the continuity density's rate; with ``antuono`` the
    first pass fills the density gradient its difference needs."""
    n = system.n_fluid
    rho = system.rho[:n].copy()
    system.vel[:] = 0.0
    system.vforce[:] = 0.0
    system.summation = False
    system.delta = delta
    system.antuono = antuono
    system.restart_lagged()  # a density set, not stepped to
    for _ in range(2 if antuono else 1):
        system.rho[:n] = rho
        system.compute_forces()
    return system.drho[:n].copy()


def test_density_diffusion_vanishes_for_uniform_density():
    system, _, _ = system_of(dict(BOX, jitter=0.2, relaxation="none"))
    system.rho[:] = system.rho0
    assert np.abs(diffusion_rate(system)).max() == 0.0


def test_density_diffusion_conserves_the_volume_integral_and_smooths_a_peak():
    system, _, _ = system_of(dict(BOX, jitter=0.2, relaxation="none"))
    n = system.n_fluid
    rng = np.random.default_rng(3)
    system.rho[:n] = system.rho0 * (1 + 0.01 * rng.standard_normal(n))
    peak = int(np.argmax(system.rho[:n]))
    rate = diffusion_rate(system)
    volume = system.mass[:n] / system.rho[:n]
    scale = np.abs(volume * rate).sum()
    assert abs(np.sum(volume * rate)) < 1e-12 * scale  # sum_a V_a drho_a/dt = 0
    assert rate[peak] < 0


def test_relaxation_settles_a_random_layout_inside_the_walls():
    system, scene, info = system_of(dict(CHANNEL, layout="random"))
    assert info["relaxation_on"]
    n = system.n_fluid
    assert np.all(np.abs(system.pos[:n, 1]) < 0.5e-3)
    info = solver.plan(dict(CHANNEL, layout="random"))
    system, scene = solver.build_system(info)
    record = solver.relax(system, scene, info["params"], info)
    assert record["relaxation_residual"] < 0.2 * record["relaxation_initial_residual"]
    assert 1 <= record["relaxation_iterations"] <= info["params"]["relaxation_iterations"]


def test_relaxation_is_recorded_and_the_random_run_starts_at_rest_density():
    ds = sph.run(dict(CHANNEL, layout="random"))
    assert ds.attrs["status"] == "completed"
    assert ds.attrs["relaxation_applied"] != "none"
    assert ds.attrs["relaxation_residual"] < ds.attrs["relaxation_initial_residual"]
    # consistent masses after relaxing: an order below the relaxation's 1 % tolerance on the
    # kernel sum (the wider support of disordered particles converges to ~3e-4 here)
    assert ds.attrs["initial_density_deviation"] < 1e-3
    assert ds.attrs["mass_iterations"] > 0


def test_relaxation_restarts_the_taylor_green_fields_at_the_settled_positions():
    system, scene, _ = system_of(dict(BOX, layout="random"), relax=True)
    n = system.n_fluid
    assert np.allclose(system.vel[:n], scene.exact_velocity(system.pos[:n], 0.0))


def test_creeping_flow_on_a_lattice_runs_without_remedies_and_unchanged():
    info = solver.plan(CHANNEL)
    assert not info["shifting_on"] and not info["relaxation_on"]
    assert info["density_diffusion_delta"] == 0.0
    assert info["smoothing_correction_on"]  # a numerical choice of every flow (sph.scheme)
    default = sph.run(CHANNEL)
    off = sph.run(dict(CHANNEL, shifting="none", relaxation="none"))
    assert np.array_equal(default["velocity_x"].values, off["velocity_x"].values)
    assert np.array_equal(default["error_l2"].values, off["error_l2"].values)
    assert default.attrs["shifting_applied"] == "none" and default.attrs["relaxation_applied"] == "none"


def test_auto_turns_the_remedies_on_where_a_case_needs_them():
    """sph.scheme's rules: disordered particles (a disordered start, or a flow not
    parallel to walls) are shifted, with the continuity density and delta-SPH and the
    wider support; a disordered start is relaxed; walls set the shift's coefficient."""
    lattice = solver.plan(dict(CHANNEL, v0=0.1))  # Re 100: rows slide, but stay rows
    assert not lattice["shifting_on"] and lattice["density_method"] == "summation"
    jittered = solver.plan(dict(CHANNEL, jitter=0.1))
    assert jittered["shifting_on"] and jittered["relaxation_on"]
    assert jittered["density_method"] == "continuity"
    assert jittered["density_diffusion_delta"] == 0.1
    assert jittered["shifting_coefficient"] == 4.0  # walled
    assert jittered["h"] / jittered["dx"] == pytest.approx(1.3)  # quintic, disordered
    assert lattice["h"] / lattice["dx"] == pytest.approx(0.8)
    tg = solver.plan(BOX)
    assert tg["shifting_on"] and tg["density_method"] == "continuity"
    assert not tg["relaxation_on"]  # a lattice start: nothing to settle
    assert tg["shifting_coefficient"] == 16.0 and tg["density_diffusion_delta"] == 0.1
    assert tg["smoothing_correction_on"]
    assert tg["h"] / tg["dx"] == pytest.approx(1.3)
    assert solver.plan(dict(CHANNEL, v0=0.1, jitter=0.1))["smoothing_correction_on"]
    assert not solver.plan(dict(CHANNEL, smoothing_correction="none"))["smoothing_correction_on"]


def test_taylor_green_at_re_100_converges_with_the_defaults():
    """Re 100 to t v0/L = 2 with the defaults (continuity density with the trapezoidal rule,
    delta-SPH, shifting, smoothing correction). Measured: error_l2 1.23 % / 0.43 % at
    16 / 25 across (0.15 % at 50)."""
    def final(across):
        ds = sph.run(dict(BOX, particles_across=across, t_end=200.0, output_interval=100.0))
        assert ds.attrs["status"] == "completed"
        return float(ds["error_l2"].values[-1]), float(ds["error_decay"].values[-1])
    (l2_16, decay_16), (l2_25, decay_25) = final(16), final(25)
    second_order = (25 / 16) ** 2  # a second-order scheme's gain from 16 to 25 across
    assert l2_25 < l2_16 / second_order and decay_25 < decay_16 / second_order
    assert l2_25 < 0.006 and decay_25 < 0.01


def lattice_laplacian_error(across):
    """(relative error of the corrected Morris Laplacian of the Taylor-Green mode on a
    lattice, h = 1.3 dx, quintic; the same with L_h - c L_h^2; c k^2)."""
    from sph import kernels
    k = kernels.get("quintic")
    dx = 1.0 / across
    h = 1.3 * dx
    reach = int(np.ceil(k.support * h / dx)) + 1
    i, j = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
    x, y = i.ravel() * dx, j.ravel() * dx
    r = np.hypot(x, y)
    inside = (r > 0) & (r < k.support * h)
    x, y, r = x[inside], y[inside], r[inside]
    dwdr = k.sigma[2] / h**3 * np.array([float(kernels.shape_derivative(k.code, q))
                                          for q in r / h])
    weight = dx * dx * dwdr / r  # eta -> 0
    moment = -np.sum(weight * r * r) / 2
    wave = 2 * np.pi
    symbol = 2 * np.sum(weight * (1 - np.cos(wave * x) * np.cos(wave * y))) / moment
    exact = -2 * wave**2
    c = kernels.smoothing_coefficient(k.code, h, k.support, 2)
    return symbol / exact - 1, (symbol - c * symbol**2) / exact - 1, c * 2 * wave**2


def test_smoothing_coefficient_is_the_lattice_laplacians_leading_error():
    """The corrected Morris Laplacian of the Taylor-Green mode is 2.5 % / 0.64 % weak at
    25 / 50 across; c k^2 from the kernel's moments predicts it within 5 %, and
    L_h - c L_h^2 leaves an error of fourth order (0.089 % at 25 across)."""
    plain_25, fixed_25, predicted_25 = lattice_laplacian_error(25)
    plain_50, fixed_50, predicted_50 = lattice_laplacian_error(50)
    for plain, predicted in ((plain_25, predicted_25), (plain_50, predicted_50)):
        assert abs(plain + predicted) < 0.05 * predicted
    assert abs(fixed_25) < 0.001 and abs(fixed_50) < abs(fixed_25) / 10


def antuono_rates(system, rho_field):
    """(Molteni, Antuono) density-diffusion rates at rest for the fluid density field."""
    system.rho[: system.n_fluid] = rho_field
    return [diffusion_rate(system, antuono=antuono) for antuono in (False, True)]


def test_antuono_diffusion_leaves_a_smooth_density_field_nearly_alone_and_conserves():
    system, _, _ = system_of(dict(BOX, particles_across=32, density_diffusion_form="antuono"))
    n = system.n_fluid
    x = system.pos[:n, 0] / system.periods[0]
    molteni, antuono = antuono_rates(system, 1000.0 * (1 + 1e-3 * np.sin(2 * np.pi * x)))
    assert np.abs(antuono).max() < 0.05 * np.abs(molteni).max()
    rng = np.random.default_rng(1)
    molteni, antuono = antuono_rates(system, 1000.0 * (1 + 1e-3 * rng.standard_normal(n)))
    volume = system.mass[:n] / system.rho[:n]
    for rate in (molteni, antuono):
        assert abs(np.sum(volume * rate)) < 1e-10 * np.sum(volume * np.abs(rate))
    assert np.sum(antuono * (system.rho[:n] - 1000.0)) < 0  # still smooths noise


def test_smoothing_correction_vanishes_for_a_uniform_previous_viscous_field():
    """-c L_h f is zero for a uniform f: the corrected forces equal the plain ones."""
    system, _, _ = system_of(dict(BOX, smoothing_correction="on"))
    c = system.smoothing_c
    assert c > 0.0
    system.viscous[:] = (5e-4, 7e-4)
    system.restart_lagged()  # set, not stepped: every pass from here sees this state
    system.compute_forces()  # system.viscous is now this pass's nu L_h u
    corrected = system.acc.copy()
    system.smoothing_c = 0.0
    system.compute_forces()
    assert np.allclose(corrected, system.acc, rtol=0, atol=1e-9 * np.abs(system.acc).max())
    system.smoothing_c = c
    system.viscous[:] = 0.0
    system.viscous[0] = (1e-3, 0.0)  # a peak: the correction acts on it and its neighbours
    system.compute_forces()
    assert not np.allclose(corrected, system.acc)


def test_smoothing_correction_reduces_the_taylor_green_decay_error():
    """Re 100, 24 across, t v0/L = 0.4: the decay error with and without the correction.
    dt_factor 1.5 (half the default sound-speed step): the correction acts on the spatial
    error, and at the default step the time error would mask it (decay 0.76 % against
    0.46 % at dt_factor 1.5, with the correction)."""
    def decay(mode):
        ds = sph.run(dict(BOX, particles_across=24, t_end=40.0, output_interval=20.0,
                          smoothing_correction=mode, dt_factor=1.5))
        assert ds.attrs["status"] == "completed"
        return float(ds["error_decay"].values[-1]), float(ds["error_l2"].values[-1])
    (d_on, l2_on), (d_off, l2_off) = decay("auto"), decay("none")
    assert d_on < 0.5 * d_off and l2_on < l2_off


def test_what_auto_resolved_to_does_not_hide_the_parameter():
    """The case file keeps the parameter as given (auto) beside what it resolved to."""
    ds = sph.run(dict(particles_across=10, length_ratio=0, jitter=0.1, t_end=0.01,
                      output_interval=0.01))
    assert ds.attrs["shifting"] == "auto" and ds.attrs["relaxation"] == "auto"
    assert ds.attrs["shifting_applied"] != "none" and ds.attrs["relaxation_applied"] != "none"
