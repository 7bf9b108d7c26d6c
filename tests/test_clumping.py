"""The lattice's health: the closest fluid pair at each output and the clumping flag
(sph.measure, sph.solver._clumping). A clump (the pairing instability of the 3D periodic
pipe at Re 100 takes the closest pair from 0.85 dx to 0.37 dx) is recorded, not a crash."""
from __future__ import annotations

import math

import numpy as np
import pytest

import sph
from cli_helpers import cli
from sph import solver


def _brute_force_nearest(pos, n_fluid, periods):
    fluid = pos[:n_fluid]
    d = fluid[:, None, :] - fluid[None, :, :]
    for axis, period in enumerate(periods):
        if period > 0:
            d[..., axis] -= period * np.round(d[..., axis] / period)
    r = np.sqrt((d**2).sum(-1))
    np.fill_diagonal(r, np.inf)
    return r.min(axis=1)


def test_closest_pair_matches_brute_force_across_the_periodic_boundary():
    info = sph.plan(dict(particles_across=8, length_ratio=0, jitter=0.3, seed=3))
    system, _ = solver.build_system(info)
    # move one particle next to another's periodic image, the closest pair then spans x
    system.pos[0, 0] = 1e-9
    period = system.periods[0]
    system.pos[1, :] = system.pos[0] + [period - 0.1 * system.dx, 0.0]
    system.update_neighbours()
    expected = _brute_force_nearest(system.pos, system.n_fluid, system.periods)
    assert expected.min() == pytest.approx(0.1 * system.dx, rel=1e-6)
    np.testing.assert_allclose(system.nearest_fluid_distances(), expected, rtol=1e-12)


def test_first_output_below_the_spacing_is_the_clumping_time():
    records = [dict(time=0.1 * k, closest_pair_spacing=c)
               for k, c in enumerate([0.9, 0.8, 0.45, 0.6, 0.3], start=1)]
    assert solver._clumping(records, 0.5) == (pytest.approx(0.3), 0.3)
    assert math.isnan(solver._clumping(records, 0.2)[0])


def test_a_lattice_run_keeps_its_spacing_and_a_jittered_one_is_flagged_only_above_it():
    lattice = sph.run(dict(particles_across=10, length_ratio=0, t_end=0.02, output_interval=0.01))
    np.testing.assert_allclose(lattice["closest_pair_spacing"].values, 1.0, rtol=1e-9)
    assert math.isnan(lattice.attrs["clumping_time"])
    assert lattice["closest_pair_spacing"].attrs["units"] == "1"
    params = dict(particles_across=10, length_ratio=0, t_end=0.02, output_interval=0.01,
                  jitter=0.3, seed=1)
    jittered = sph.run(params)
    closest = jittered.attrs["closest_pair_spacing_min"]
    assert 0.0 < closest < 1.0
    assert math.isnan(jittered.attrs["clumping_time"])  # relaxed: well above half a spacing
    strict = sph.run(dict(params, clumping_spacing=min(1.0, closest * 1.01)))
    assert strict.attrs["status"] == "completed"
    below = np.flatnonzero(strict["closest_pair_spacing"].values < closest * 1.01)
    assert strict.attrs["clumping_time"] == pytest.approx(float(strict.time[below[0]]))
    # the flag is a measurement: it does not touch the trajectory
    np.testing.assert_array_equal(strict["error_l2"].values, jittered["error_l2"].values)


def test_the_command_line_says_when_particles_clumped(tmp_path):
    common = ["--set", "particles_across=10", "--set", "length_ratio=0", "--set",
              "t_end=0.02", "--set", "output_interval=0.01", "--set", "jitter=0.3", "--quiet"]
    result = cli("run", "--out", str(tmp_path / "a.nc"), *common, "--set", "clumping_spacing=1")
    assert result.returncode == 0, result.stderr
    assert "completed" in result.stderr and "particles clumped from t = 0.01 s" in result.stderr
    result = cli("run", "--out", str(tmp_path / "b.nc"), *common)
    assert result.returncode == 0 and "clumped" not in result.stderr
