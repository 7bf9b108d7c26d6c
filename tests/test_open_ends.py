"""Open ends (sph.open_ends, scenes open_channel and open_pipe): particles created and
removed without loss, mass to round-off, the Hagen-Poiseuille flow rate, the entrance
length's growth with Re, the capacity guard and refused input."""
import math

import numpy as np
import pytest

from cli_helpers import cli
from sph import measure, open_ends, solver
from sph.params import ParameterError
from sph.scenes import open_flow

NU, D = 1e-6, 1e-3


def channel(**overrides):
    """open_channel at Re = U D / nu = 1 (v0 = 1.5 U), 10 across, 5 D between the planes."""
    case = dict(scene="open_channel", particles_across=10, length_ratio=5.0, inlet="pressure",
                v0=1.5e-3, t_end=1.0, output_interval=0.1)
    case.update(overrides)
    return case


@pytest.fixture(scope="module")
def pressure_driven():
    return solver.run(channel())


def test_every_particle_is_accounted_for(pressure_driven):
    ds = pressure_driven
    assert ds.attrs["status"] == "completed"
    created, removed = ds.particles_created.values, ds.particles_removed.values
    assert created[-1] > 50 and removed[-1] > 50  # the fluid was renewed several layers deep
    initial = ds.attrs["fluid_particles"]
    np.testing.assert_array_equal(ds.particles_in_domain.values, initial + created - removed)
    np.testing.assert_array_equal(ds.particles_in_domain.values, ds.particles_fluid.values
                                  + ds.particles_inlet.values + ds.particles_outlet.values)
    # mass in the domain = initial + created - removed, to round-off
    assert np.abs(ds.mass_balance_error.values).max() < 1e-13
    # the buffers never empty: the inlet buffer is short by at most the columns whose new
    # particles wait (sph.open_ends.LAG), 10 per column
    waiting = math.ceil(open_ends.LAG * ds.attrs["support_radius"] / ds.attrs["dx"]) + 1
    assert ds.particles_inlet.values.min() >= (ds.attrs["buffer_columns"] - waiting) * 10


def test_no_particle_is_lost_or_duplicated_at_the_planes(pressure_driven):
    """The last snapshot: no two particles closer than half a spacing (a duplicate, or a
    clone placed on a neighbour), no gap wider than two spacings along a row of the inlet
    buffer (a lost particle), every particle inside the walls."""
    ds = pressure_driven
    kind = ds.particle_kind.values[-1]
    present = kind >= 0
    x, y = ds.position_x.values[-1][present], ds.position_y.values[-1][present]
    dx = ds.attrs["dx"]
    points = np.column_stack([x, y])
    from scipy.spatial import cKDTree
    distance, _ = cKDTree(points).query(points, k=2)
    assert distance[:, 1].min() > 0.5 * dx
    assert np.abs(y).max() < D / 2
    inlet = kind[present] == open_ends.INLET
    rows = np.floor((y[inlet] + D / 2) / dx)
    for row in np.unique(rows):
        along = np.sort(x[inlet][rows == row])
        assert len(along) >= ds.attrs["buffer_columns"] - 1
        assert np.diff(along).max() < 2 * dx


def test_hagen_poiseuille_flow_rate_and_start_up(pressure_driven):
    """Q = 2 d^3 dp / (3 mu L) within 1 % (the issue's target; measured 0.65 % at 10 across)
    and the start-up series with F = dp / (rho L) within 1 % over the fluid away from the
    planes: with the wall model blind to the pressure gradient the flow rate ran 10 % high in
    the pipe, and without the first-moment renormalisation the profile 1.7 % low here."""
    ds = pressure_driven
    d, dp, length = D / 2, ds.attrs["pressure_drop_applied"], ds.attrs["segment_length"]
    expected = 2 * d**3 * dp / (3 * 1000.0 * NU * length)
    assert ds.attrs["developed_flow_rate"] == pytest.approx(expected, rel=1e-12)
    steady = ds.flow_rate.values[-3:].mean()  # t >= 0.8 s: 1 - exp(-pi^2 0.8) from steady
    assert steady == pytest.approx(expected, rel=0.01)
    assert ds.error_l2.values[-4:].max() < 0.01
    # the pressure is linear along the channel within 1 % of dp away from the buffers
    line = ds.pressure_along_x.values[-1]
    x = ds.x.values
    linear = dp * (1 - x / length)
    assert np.nanmax(np.abs(line - linear)) < 0.01 * dp


def test_entrance_length_grows_with_reynolds_number(tmp_path, monkeypatch):
    """Plug inflow at Re 10 and 50, 10 across: the development length grows with Re (by more
    than half, Durst et al. 2005's ratio being 2.9). No bound against the correlation: at 10
    across the 99 % point moves by tens of percent with the domain's length and the run's
    (the study page's open_entrance_* cases: +48 % and +85 % at Re 10, 4 D long, over 3 and 10
    flow-through times)."""
    lengths = {}
    for reynolds, ratio, t_end in ((10, 3.0, 0.6), (50, 5.0, 0.3)):
        u = reynolds * NU / D
        ds = solver.run(channel(inlet="plug", v0=1.5 * u, length_ratio=ratio, t_end=t_end,
                                output_interval=t_end / 6))
        assert ds.attrs["status"] == "completed", ds.attrs["divergence_reason"]
        # particles created at the inlet never land on another one (a clump, sph.solver)
        assert ds.attrs["closest_pair_spacing_min"] > ds.attrs["clumping_spacing"]
        assert math.isnan(ds.attrs["clumping_time"])
        # a uniform inflow fills its buffer column by column: never more than full (a fluid
        # particle pushed back across the plane, kept, would add one), and short by at most
        # the columns whose new particles wait (sph.open_ends.LAG)
        full = ds.attrs["buffer_columns"] * 10
        waiting = math.ceil(open_ends.LAG * ds.attrs["support_radius"] / ds.attrs["dx"]) + 1
        assert ds.particles_inlet.values.max() <= full
        assert ds.particles_inlet.values.min() >= full - 10 * waiting
        lengths[reynolds] = ds.attrs["entrance_length"]
        assert math.isfinite(lengths[reynolds])
        ds.to_netcdf(tmp_path / f"re{reynolds}.nc")
    assert lengths[50] > 1.5 * lengths[10]
    # the study's table sets each beside the flat-inlet solution (coarse here, for time):
    # the whole development line is nearer it than the plug's own deficit (1/3)
    from sph.study import entrance_reference, open_flow as open_study

    monkeypatch.setattr(entrance_reference, "CELLS_ACROSS", 10)
    open_study._flat_inlet.cache_clear()
    files = {f"re{re}": tmp_path / f"re{re}.nc" for re in lengths}
    cases = open_study.case_table(files)
    table = open_study.entrance_lengths(cases)
    text = open_study.sentence(cases)
    # the pipeline computes the table once (rule open_table) for the page and the landing
    # section: its CSV gives the same sentence
    open_study.write_table(tmp_path / "open.csv", files, tmp_path / "open.npz")
    assert open_study.sentence(open_study.read_table(tmp_path / "open.csv")) == text
    # and stores the flat-inlet solutions it used, which the page then reads, not solves
    solved = {r.reynolds: open_study.flat_inlet(r.scene, r.reynolds) for r in table.itertuples()}
    open_study._flat_inlet.cache_clear()

    def no_solve(*args, **kwargs):
        raise AssertionError("solved again")

    monkeypatch.setattr(entrance_reference, "development", no_solve)
    monkeypatch.setattr(open_study, "_STORED", {})
    assert open_study.load_references(tmp_path / "open.npz") == 2
    for reynolds, solution in solved.items():
        stored = open_study.flat_inlet(table.scene.iloc[0], reynolds)
        np.testing.assert_array_equal(stored.ratio, solution.ratio)
        assert stored.length_over_d() == solution.length_over_d()
    open_study._flat_inlet.cache_clear()
    assert len(table) == 2
    assert (open_study.health(cases)["closest_pair_spacing_min"] > 0.5).all()
    for row in table.itertuples():
        assert math.isclose(row.flat_inlet_error, row.entrance_length_over_d / row.flat_inlet_over_d - 1)
        assert 0 < row.development_line_rms <= row.development_line_error < 1 / 3
        # against the flow's own developed value the 99 % point moves the way that value
        # lies from 1: later where the discrete profile's centre line runs above the flux's
        # parabola, earlier where below
        shift = row.own_developed_over_d - row.entrance_length_over_d
        assert math.isfinite(shift) and np.sign(shift) == np.sign(row.downstream_deficit)
        # the duct carries the inflow: near the outlet the centre line is the plug's developed
        # one within the 10-across runs' few percent (the extended study's: -1 to -7 %), and
        # the particles there neither gather nor thin by more than the window's lattice
        # rows (10 % at this resolution and length)
        assert abs(row.centreline_against_inflow) < 0.1
        assert abs(row.downstream_crowding) < 0.1
        # the page's sentence carries them beside the length
        assert (f"centre line {100 * row.centreline_against_inflow:+.2g} % against the inflow's"
                in text)


def test_development_ratio_reads_the_shape_not_the_bulk_speed():
    """The development measure (sph.measure.development_ratio) is 1 for a developed
    profile at any particle positions and volumes whatever each section's bulk speed (the
    density's change along a weakly compressible duct and a sound wave move the whole
    section), and below 1 on the axis of a flatter, developing profile."""
    rng = np.random.default_rng(3)
    n, radius, bins = 6000, 0.5, 6
    which = rng.integers(0, bins, n)
    r = radius * np.sqrt(rng.uniform(0, 1, n))  # a disordered pipe section
    volume = rng.uniform(0.5, 1.5, n)
    bulk = 1 + 0.03 * np.arange(bins)  # a different bulk speed in each bin
    axis = r < 0.1 * radius
    inside = np.ones(n, bool)
    developed = bulk[which] * (1 - (r / radius) ** 2)
    ratio = measure.development_ratio(which, bins, r, developed, volume, radius, inside, axis)
    np.testing.assert_allclose(ratio, 1.0, rtol=1e-12)
    flatter = bulk[which] * (1 - (r / radius) ** 4)  # more of the flux near the wall
    ratio = measure.development_ratio(which, bins, r, flatter, volume, radius, inside, axis)
    # exact for a uniform sample: u_c / (2 x mean) = 1 / (2 x 2/3) = 0.75, within sampling
    assert np.all(np.abs(ratio - 0.75) < 0.03)


def test_capacity_guard_stops_the_run_as_diverged(monkeypatch):
    """With no margin over the initial count, the plug inflow's first new layer (created
    before the outlet has removed one) exceeds the capacity: the run stops, says why, and
    keeps what it measured."""
    monkeypatch.setattr(open_flow, "CAPACITY_MARGIN", 1.0)
    ds = solver.run(channel(inlet="plug", v0=1.5e-2, length_ratio=3.0, t_end=0.1,
                            output_interval=0.01))
    assert ds.attrs["status"] == "diverged"
    assert "capacity" in ds.attrs["divergence_reason"]


def test_memory_estimate_counts_the_capacity(monkeypatch):
    base = solver.plan(channel())["memory_bytes"]
    monkeypatch.setattr(open_flow, "CAPACITY_MARGIN", 2.0)
    assert solver.plan(channel())["memory_bytes"] > base


@pytest.mark.parametrize("settings,name", [
    (dict(inlet="plug", pressure_drop=1.0), "pressure_drop"),
    (dict(buffer_depth=1.0), "buffer_depth"),
    (dict(length_ratio=0.0), "length_ratio"),
    (dict(scene="poiseuille", inlet="plug"), "inlet"),
    (dict(viscous_integrator="rkl2"), "viscous_integrator"),
    (dict(body_force=1.0), "body_force"),
])
def test_bad_input_is_refused_by_name(settings, name):
    case = channel(**settings)
    if case["scene"] == "poiseuille":
        case.pop("length_ratio")
    with pytest.raises(ParameterError) as error:
        solver.plan(case)
    assert error.value.name == name


def test_cli_refuses_bad_open_input_with_exit_2_before_work(tmp_path):
    out = tmp_path / "case.nc"
    result = cli("run", "--out", str(out), "--set", "scene=open_channel", "--set",
                 "inlet=plug", "--set", "pressure_drop=2.0")
    assert result.returncode == 2
    assert "pressure_drop" in result.stderr and not out.exists()


def test_renumbering_keeps_every_particle_state():
    """A permutation of the fluid particles mid-run changes nothing but the order: every
    per-particle array, the lagged corrections' histories included, moves with them (the
    sums then run in another order: equal to round-off)."""
    case = dict(scene="poiseuille", particles_across=10, length_ratio=0, t_end=0.01,
                output_interval=0.01, viscous_integrator="explicit")
    runs = []
    for permute in (False, True):
        info = solver.plan(case)
        system, _ = solver.build_system(info)
        solver.start(system)
        for step in range(12):
            system.step(info["dt"])
            if permute and step == 5:
                order = np.random.default_rng(1).permutation(system.n_fluid)
                system.renumber_fluid(order)
                inverse = np.argsort(order)
        runs.append(system)
    plain, permuted = runs
    n = plain.n_fluid
    np.testing.assert_allclose(permuted.vel[:n][inverse], plain.vel[:n], rtol=0, atol=1e-13 * 1.25e-5)
    np.testing.assert_allclose(permuted.pos[:n][inverse], plain.pos[:n], rtol=0, atol=1e-15)


def test_open_pipe_flow_rate_at_coarse_resolution():
    """The 3D pipe, 8 across, 3 D long: the flow rate against Q = pi R^4 dp / (8 mu L) within
    3 % at t = 0.3 s (0.99 of steady: exp(-(2 j01)^2 0.3 nu/D^2) ~ 0.1 % left); the periodic
    pipe at this resolution is 2.6 % above its exact flux too."""
    ds = solver.run(dict(scene="open_pipe", particles_across=8, length_ratio=3.0,
                         inlet="pressure", v0=2e-3, t_end=0.3, output_interval=0.1))
    radius, dp, length = D / 2, ds.attrs["pressure_drop_applied"], ds.attrs["segment_length"]
    expected = math.pi * radius**4 * dp / (8 * 1000.0 * NU * length)
    assert ds.attrs["developed_flow_rate"] == pytest.approx(expected, rel=1e-12)
    assert ds.flow_rate.values[-1] == pytest.approx(expected, rel=0.03)
    assert np.abs(ds.mass_balance_error.values).max() < 1e-13


def test_the_pressure_driven_channel_keeps_its_lattice():
    """Sliding rows past open ends keep their spacing: 10 across at Re 1, to t = 4 s (0.8
    flow-through times; the health study's run keeps 0.998 dx over 50 s). The pressure's
    level in the pair sums acts as a background pressure; taken out (the pair sums seeing
    only the deviation from its line along the duct, 1f894c1) the closest pair fell to
    0.90 dx by 2.5 s and the run diverged at 3.1 s, while the periodic channel at the same
    sound speed keeps 1.0 dx: the ends seed what the level holds down."""
    ds = solver.run(channel(t_end=4.0, output_interval=0.5))
    assert ds.attrs["status"] == "completed"
    assert ds.closest_pair_spacing.values.min() > 0.95


def test_export_writes_each_snapshot_s_own_particles(pressure_driven, tmp_path):
    """ParaView gets, per snapshot, the particles present then (the count changes; the
    file pads), with their kind."""
    import meshio

    from sph import export, io

    path = io.write_dataset(pressure_driven, tmp_path / "open.nc")
    written = export.export_vtu(path, tmp_path / "vtu")
    kinds = pressure_driven.particle_kind.values
    for index, file in enumerate(sorted(p for p in written if p.name.startswith("particles_"))):
        mesh = meshio.read(file)
        present = kinds[index] >= 0
        assert len(mesh.points) == present.sum()
        np.testing.assert_array_equal(mesh.point_data["kind"], kinds[index][present])
        assert np.isfinite(mesh.points).all()


def test_a_wall_sliding_carries_no_mass_across_it():
    """The continuity equation sees a wall's normal velocity only (sph.equations): fluid at
    rest beside a wall whose halves slide at different speeds (as beside an inlet buffer)
    keeps its density exactly, where the full wall velocity gave a rate of order rho U / h
    by the jump (no density diffusion: it would act on the kernel sum's own unevenness
    next to the walls). Positive control: a wall moving into the fluid does compress it."""
    info = solver.plan(dict(scene="couette", particles_across=10, density_method="continuity",
                            density_diffusion=0.0, t_end=0.01, output_interval=0.01))
    system, _ = solver.build_system(info)
    system.vel[:] = 0.0
    system.vforce[:] = 0.0  # the velocity the force pass sees
    x = system.pos[system.n_fluid:, 0]
    system.wall_velocity[:] = 0.0
    system.wall_velocity[x < np.median(x), 0] = 1e-2
    system.update_neighbours()
    system.compute_forces()
    assert np.abs(system.drho[: system.n_fluid]).max() == 0.0
    system.wall_velocity[:] = -1e-2 * system.wall_normal  # into the fluid
    system.compute_forces()
    assert system.drho[: system.n_fluid].max() > 0.0


def test_walls_beside_a_velocity_inlet_move_with_the_inflow():
    """Upstream of the inlet plane the problem's boundary is the inflow (sph.scenes.open_flow):
    the walls beside the inlet buffer slide at the plug's speed (a parabolic inflow's is 0
    there), those downstream of the plane are at rest; a pressure inlet's walls rest."""
    from sph import scenes

    for inlet, speed in (("plug", 1.0e-2), ("profile", 0.0), ("pressure", 0.0)):
        info = solver.plan(channel(inlet=inlet, v0=1.5e-2, t_end=0.01, output_interval=0.01))
        scene = scenes.build(info["params"])
        upstream = scene.wall_position[:, 0] < 0.0
        np.testing.assert_allclose(scene.wall_velocity[upstream, 0], speed, rtol=1e-12)
        assert not scene.wall_velocity[~upstream].any()
        assert not scene.wall_velocity[:, 1:].any()


def test_batch_error_is_the_scatter_of_consecutive_batch_readings():
    """The open page's spreads (sph.study.open_flow.batch_error): zero for a steady series,
    the standard error of the batch means for a known one, read through a nonlinear
    reading per batch, and unknown with fewer outputs than batches."""
    from sph.study import open_flow as open_study

    k = open_study.BATCHES
    assert open_study.batch_error(np.full(3 * k, 2.5)) == 0.0
    means = np.arange(k, dtype=float)  # batch j holds three outputs averaging j
    series = np.repeat(means, 3) + np.tile([-0.1, 0.0, 0.1], k)
    assert open_study.batch_error(series) == pytest.approx(np.std(means, ddof=1) / math.sqrt(k))
    lines = np.repeat(means, 3)[:, None] * np.ones((1, 4))  # each output a line of 4 bins
    assert open_study.batch_error(lines, lambda line: line[0] ** 2) == pytest.approx(
        np.std(means**2, ddof=1) / math.sqrt(k))
    assert math.isnan(open_study.batch_error(np.ones(k - 1)))


def test_pressure_driven_sentence_reads_each_scene_at_its_finest_resolution():
    """The landing sentence's Hagen-Poiseuille part: per scene the finest resolution's worst
    flow-rate and start-up errors over its drops, not the worst of every resolution (the
    8-across pipe's +1.9 % said nothing of the 20-across target)."""
    import pandas as pd

    from sph.study import open_flow as open_study

    table = pd.DataFrame({
        "scene": ["open_pipe"] * 4 + ["open_channel"] * 2,
        "inlet": ["pressure"] * 6, "status": ["completed"] * 6,
        "particles_across": [8, 8, 20, 20, 10, 20],
        "pressure_drop": [0.05, 0.1, 0.08, 0.16, 0.03, 0.03], "reynolds": [1.0] * 6,
        "flow_rate_error": [0.019, 0.018, -0.0009, -0.0012, 0.0073, 0.003],
        "start_up_error": [0.042, 0.037, 0.0184, 0.0183, 0.011, 0.0073]})
    text = open_study.sentence(table)
    assert "open_pipe 20 across: flow rate within 0.12 %, start-up within 1.8 % (2 pressure drops)" in text
    assert "open_channel 20 across: flow rate within 0.3 %, start-up within 0.73 % (1 pressure drop)" in text
    assert "1.9 %" not in text and "4.2 %" not in text
