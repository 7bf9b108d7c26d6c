"""Scenes: each one module that owns its geometry; the core runs only what a scene needs."""
import re
from pathlib import Path

import numpy as np
import pytest

import sph
from sph import params, scenes, solver
from sph.solver import build_system, plan, start

CORE = ["equations.py", "integrator.py", "neighbours.py", "solver.py", "measure.py", "io.py",
        "regularisation.py", "budget.py", "scheme.py", "kernels.py"]


def test_every_scene_name_has_its_module():
    for name in params.SCENES:
        module = scenes.module(name)
        assert callable(module.geometry) and callable(module.build)


def test_the_core_knows_no_geometry():
    """No scene names, no half-width and no planar-wall test outside sph/scenes/."""
    root = Path(sph.__file__).parent
    for name in CORE:
        text = (root / name).read_text()
        for scene in params.SCENES:
            assert not re.search(rf"['\"]{scene}['\"]", text), (name, scene)
        assert "half_width" not in text and "pos[b, 1] > 0" not in text, name


@pytest.mark.parametrize("scene,dim,walls", [("poiseuille", 2, True), ("couette", 2, True),
                                             ("pipe", 3, True), ("taylor_green", 2, False)])
def test_scenes_build_only_what_they_need(scene, dim, walls):
    # the vortex's box is square: it takes no length_ratio
    extra = dict(v0=1e-3, diameter=0.1) if scene == "taylor_green" else dict(length_ratio=0)
    info = plan(dict(scene=scene, particles_across=10, t_end=0.01, output_interval=0.01,
                     **extra))
    system, built = build_system(info)
    assert system.pos.shape[1] == dim and system.vel.shape[1] == dim
    assert (system.n_total > system.n_fluid) == walls
    assert info["fluid_particles"] == system.n_fluid
    assert info["wall_particles"] == system.n_total - system.n_fluid
    start(system)
    for _ in range(3):
        system.step(info["dt"])
    # a scene without walls runs no wall loop; one with walls runs it every force pass
    wall_passes = system.calls["extrapolate_walls"]
    assert wall_passes == (system.calls["force_pass"] if walls else 0)
    assert system.calls["force_pass"] >= 4  # the start's and one per step
    if walls:
        normal = built.wall_normal
        np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0)
        assert np.all(built.wall_distance > 0)
        # the wall surface (position minus distance along the normal) has no fluid behind it
        surface = built.wall_position - built.wall_distance[:, None] * normal
        assert not built.escaped(surface - 1e-12 * normal).any()


def test_pipe_wall_data_describes_the_cylinder():
    info = plan(dict(scene="pipe", particles_across=10, length_ratio=0))
    built = scenes.build(info["params"])
    radius = info["params"]["diameter"] / 2
    r = np.hypot(built.wall_position[:, 1], built.wall_position[:, 2])
    np.testing.assert_allclose(built.wall_distance, r - radius)
    np.testing.assert_allclose(built.wall_curvature, 1 / radius)
    fluid_r = np.hypot(built.fluid_position[:, 1], built.fluid_position[:, 2])
    assert fluid_r.max() == pytest.approx(radius - 0.5 * info["dx"])


def test_couette_converges_to_its_series():
    """Start-up Couette at nu t/D^2 = 0.1: second order from 10 to 20 across (>= 3x),
    and the issue's bound 0.1 % at 40 across, at the start-up time and at steady state."""
    def error(across):
        ds = sph.run(dict(scene="couette", particles_across=across, length_ratio=0,
                          t_end=1.0, output_interval=0.1))
        assert ds.attrs["status"] == "completed"
        return ds.error_l2.sel(time=[0.1, 1.0]).values

    e10, e20, e40 = error(10), error(20), error(40)
    assert e20[0] < e10[0] / 3
    assert np.all(e40 <= 1e-3), e40


def test_walls_false_measures_against_uniform_acceleration():
    """Periodic in y too: the exact solution is u = F t, not the channel series."""
    ds = sph.run(dict(particles_across=12, length_ratio=0, walls=False, t_end=0.1,
                      output_interval=0.05))
    assert ds.attrs["status"] == "completed"
    assert "u = F t" in ds.attrs["exact_solution"]
    assert float(ds.error_l2.max()) < 1e-6


def test_a_particle_through_a_wall_is_a_divergence_that_says_where():
    info = plan(dict(scene="pipe", particles_across=8, length_ratio=0))
    system, scene = solver.build_system(info)
    assert solver._divergence(system, scene, info["params"], info) == ""
    system.pos[5, 1:] = [1e-3, 2e-3]  # beyond the 0.5 mm radius
    reason = solver._divergence(system, scene, info["params"], info)
    assert reason.startswith("fluid particle crossed a wall (1 outside")
    assert "0.001, 0.002) m" in reason
