"""The flat-inlet Navier-Stokes reference of the open ducts' development length
(sph.study.entrance_reference): mass conserved, second order, the developed flow and both
limits of Durst et al. 2005's correlation."""
import numpy as np
import pytest

from sph.study.entrance_reference import development


@pytest.mark.parametrize("axisymmetric, developed", [(False, 1.5), (True, 2.0)])
def test_mass_is_conserved_and_the_outlet_is_developed_to_second_order(axisymmetric, developed):
    """Every section carries the inflow (the discrete continuity is exact: round-off), and
    the outlet's centre-line speed tends to the parabola's, 1.5 U (channel) or 2 U (pipe),
    at second order: below (cell / R)^2 and falling by at least 3.5 (4 at second order)
    per halved cell."""
    errors = []
    for cells in (10, 20):
        solution = development(10.0, axisymmetric, cells_across=cells)
        assert np.abs(solution.flux - 1).max() < 1e-9
        errors.append(abs(solution.developed_centreline / developed - 1))
    assert errors[1] < (1 / 20) ** 2
    assert errors[0] / errors[1] > 3.5


def test_development_length_converges_at_second_order():
    """Channel at Re 10: the change of L_e per halved cell falls by at least 3 (4 at second
    order; the 99 % point is interpolated between faces, which can cost some)."""
    lengths = [development(10.0, False, cells_across=cells).length_over_d() for cells in (10, 20, 40)]
    assert abs(lengths[0] - lengths[1]) / abs(lengths[1] - lengths[2]) > 3.0


@pytest.mark.parametrize("axisymmetric, low, high", [
    (False, 0.625, 0.637),  # Atkinson et al. 1969: 0.625; Durst et al.: 0.631
    (True, 0.59, 0.619),  # Atkinson et al. 1969: 0.59; Durst et al.: 0.619
])
def test_creeping_flow_limit(axisymmetric, low, high):
    """At Re -> 0 the development length is the published creeping-flow one: between
    Atkinson et al.'s and Durst et al.'s values (1 % wider for the channel, where the two
    are 1 % apart), at 20 cells."""
    length = development(0.01, axisymmetric, cells_across=20).length_over_d()
    assert low <= length <= high


def test_pipe_reaches_durst_slope_at_re_100():
    """Past the blend the pipe's L_e / D follows Durst et al.'s correlation, whose slope
    0.0567 Re is their own fit of such solutions: within 1 % at Re 100 (20 cells)."""
    length = development(100.0, True, cells_across=20).length_over_d()
    durst = (0.619**1.6 + (0.0567 * 100) ** 1.6) ** (1 / 1.6)
    assert abs(length / durst - 1) < 0.01


def test_refuses_a_non_positive_reynolds_number():
    with pytest.raises(ValueError, match="reynolds"):
        development(0.0, False)
