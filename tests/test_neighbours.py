"""The cell-list Verlet lists (sph.neighbours) against a brute-force search."""
import numpy as np
import pytest

from sph import neighbours, solver


def brute_force(position, n_fluid, radius, periods):
    """Sorted rows of every fluid-fluid and fluid-wall pair within radius (minimum image)."""
    d = position[:, None, :] - position[None, :, :]
    for k, period in enumerate(periods):
        if period > 0:
            d[..., k] -= period * np.round(d[..., k] / period)
    close = np.einsum("ijk,ijk->ij", d, d) <= radius * radius
    np.fill_diagonal(close, False)
    wall = np.arange(len(position)) >= n_fluid
    close[np.ix_(wall, wall)] = False
    return [np.flatnonzero(row) for row in close]


def rows(nl):
    return [np.sort(nl.neighbours[nl.offsets[a]:nl.offsets[a + 1]])
            for a in range(len(nl.offsets) - 1)]


@pytest.mark.parametrize("params", [
    dict(scene="taylor_green", particles_across=24, jitter=0.3, relaxation="none"),  # 2D periodic
    dict(particles_across=12, length_ratio=0),  # walls, shortest segment: fewer than 3 cells along x
    dict(particles_across=10, walls=False, length_ratio=0),  # periodic both ways, tiny box
    dict(scene="pipe", particles_across=8, length_ratio=1),  # 3D, curved walls
    dict(scene="couette", particles_across=10, layout="random"),
])
def test_cell_list_finds_exactly_the_pairs_within_the_radius(params):
    info = solver.plan(dict(params, t_end=0.01, output_interval=0.01))
    system, _ = solver.build_system(info)
    radius = system.support * system.h + system.skin
    nl = neighbours.build(system.pos, system.n_fluid, radius, system.periods)
    expected = brute_force(system.pos, system.n_fluid, radius, system.periods)
    assert nl.pairs == sum(len(row) for row in expected)
    assert all(np.array_equal(got, want) for got, want in zip(rows(nl), expected))


def test_cell_list_rows_do_not_depend_on_the_thread_count():
    import numba

    info = solver.plan(dict(scene="taylor_green", particles_across=24, jitter=0.3,
                            relaxation="none", t_end=0.01, output_interval=0.01))
    system, _ = solver.build_system(info)
    radius = system.support * system.h + system.skin
    built = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        numba.set_num_threads(threads)
        built.append(neighbours.build(system.pos, system.n_fluid, radius, system.periods))
    numba.set_num_threads(1)
    assert np.array_equal(built[0].offsets, built[1].offsets)
    assert np.array_equal(built[0].neighbours, built[1].neighbours)
