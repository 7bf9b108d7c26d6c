"""The discretised equations, as gather loops over the neighbour list.

Arrays hold fluid particles first (indices < n_fluid), then wall particles.
Every loop writes only its own particle's entry: no atomics, and the results
do not depend on the number of threads.
"""
from __future__ import annotations

import math

from numba import njit, prange

from .kernels import shape, shape_derivative

# Pair loops may reassociate and use reciprocals; NaN and infinity keep their IEEE
# meaning so the health check still sees a blow-up. Same binary and inputs give the
# same bits.
PAIR_MATH = {"nsz", "arcp", "contract", "reassoc"}


@njit(cache=True, inline="always")
def minimum_image(d, period):
    if period > 0.0:
        if d > 0.5 * period:
            d -= period
        elif d < -0.5 * period:
            d += period
    return d


@njit(cache=True, inline="always")
def separation(pos, a, b, length, height):
    """(x, y, |r|) of r_a - r_b, nearest periodic image."""
    rx = minimum_image(pos[a, 0] - pos[b, 0], length)
    ry = minimum_image(pos[a, 1] - pos[b, 1], height)
    return rx, ry, math.sqrt(rx * rx + ry * ry)


@njit(cache=True, inline="always")
def pressure_from_density(rho, rho0, c0, gamma, tait):
    """Tait (Monaghan 1994; thesis eq. 1.44) or linear equation of state."""
    if tait:
        return rho0 * c0 * c0 / gamma * ((rho / rho0) ** gamma - 1.0)
    return c0 * c0 * (rho - rho0)


@njit(cache=True, inline="always")
def density_from_pressure(p, rho0, c0, gamma, tait):
    if tait:
        base = 1.0 + p * gamma / (rho0 * c0 * c0)
        return rho0 * max(base, 1e-12) ** (1.0 / gamma)
    return rho0 + p / (c0 * c0)


@njit(parallel=True, cache=True, fastmath=PAIR_MATH)
def summation_density(pos, n_fluid, offsets, neighbours, mass, kcode, h, sigma, support,
                      length, height, rho0, c0, gamma, tait, rho, p, inv_rho, p_over_rho2):
    """rho_a = sum_b m W_ab, self term included (Monaghan 1992), then the equation of state."""
    norm = sigma / (h * h)
    inv_h = 1.0 / h
    self_term = mass * norm * shape(kcode, 0.0)
    for a in prange(n_fluid):
        total = 0.0
        for k in range(offsets[a], offsets[a + 1]):
            b = neighbours[k]
            q = separation(pos, a, b, length, height)[2] * inv_h
            if q < support:
                total += shape(kcode, q)
        rho[a] = self_term + mass * norm * total
        state(a, rho, rho0, c0, gamma, tait, p, inv_rho, p_over_rho2)


@njit(parallel=True, cache=True)
def continuity_rate(pos, vel, n_fluid, offsets, neighbours, mass, kcode, h, sigma, support,
                    length, height, drho):
    """drho_a/dt = sum_b m (v_a - v_b) . grad_a W_ab; walls move with the wall (at rest)."""
    norm = sigma / (h * h * h)
    for a in prange(n_fluid):
        total = 0.0
        for k in range(offsets[a], offsets[a + 1]):
            b = neighbours[k]
            rx, ry, r = separation(pos, a, b, length, height)
            q = r / h
            if q < support and r > 0.0:
                vbx, vby = (vel[b, 0], vel[b, 1]) if b < n_fluid else (0.0, 0.0)
                f = mass * norm * shape_derivative(kcode, q) / r
                total += f * ((vel[a, 0] - vbx) * rx + (vel[a, 1] - vby) * ry)
        drho[a] = total


@njit(parallel=True, cache=True)
def extrapolate_walls(pos, vel, rho, p, n_fluid, n_total, offsets, neighbours, kcode, h,
                      sigma, support, length, height, force_x, force_y, rho0, c0, gamma, tait,
                      inv_rho, p_over_rho2):
    """Wall pressure, density and mirrored velocity from the fluid (Adami et al. 2012, eqs 22, 27).

    p_w = (sum_f p_f W_wf + g . sum_f rho_f r_wf W_wf) / sum_f W_wf with g the body force
    (the walls do not accelerate); v_w = -sum_f v_f W_wf / sum_f W_wf (wall at rest).
    """
    norm = sigma / (h * h)
    for w in prange(n_fluid, n_total):
        weight = 0.0
        pressure = 0.0
        head = 0.0
        ux = 0.0
        uy = 0.0
        for k in range(offsets[w], offsets[w + 1]):
            f = neighbours[k]
            rx, ry, r = separation(pos, w, f, length, height)
            q = r / h
            if q < support:
                wf = norm * shape(kcode, q)
                weight += wf
                pressure += p[f] * wf
                head += rho[f] * (force_x * rx + force_y * ry) * wf
                ux += vel[f, 0] * wf
                uy += vel[f, 1] * wf
        if weight > 0.0:
            p[w] = (pressure + head) / weight
            vel[w, 0] = -ux / weight
            vel[w, 1] = -uy / weight
        else:
            p[w] = 0.0
            vel[w, 0] = 0.0
            vel[w, 1] = 0.0
        rho[w] = density_from_pressure(p[w], rho0, c0, gamma, tait)
        inv_rho[w] = 1.0 / rho[w]
        p_over_rho2[w] = p[w] * inv_rho[w] * inv_rho[w]


@njit(parallel=True, cache=True, fastmath=PAIR_MATH)
def accelerations(pos, vel, inv_rho, p_over_rho2, n_fluid, offsets, neighbours, wall_depth,
                  half_width, mass, kcode, h, sigma, support, length, height, nu, eta2, force_x,
                  force_y, alpha, c0, morris_walls, beta_max, correction, moment, acc):
    """Pressure gradient, laminar viscosity, artificial viscosity and body force.

    Pressure: -sum_b m (p_a/rho_a^2 + p_b/rho_b^2) grad_a W_ab (thesis eq. 1.36).
    Viscosity: sum_b m (mu_a + mu_b)/(rho_a rho_b) r_ab.grad_a W_ab/(r^2 + eta^2) v_ab
    (Morris, Fox & Zhu 1997, eq. 8), with mu = rho nu so the fluid has exactly nu.
    Morris walls: v_ab = min(beta_max, 1 + d_b/d_a) v_a, the linear extrapolation of the
    velocity through zero at the wall (Morris 1997, sect. 3.2); otherwise the wall
    velocity is the Adami mirror value stored in vel.
    Artificial viscosity: Monaghan 1992, thesis eq. 1.45.
    Laplacian correction: the viscous pair term is scaled by (c_a + c_b)/2 (c_a for a wall
    neighbour), where c = 1 / moment and moment_a = sum_b V_b (-r dW/dr) r^2/(r^2+eta^2) / 2
    equals 1 for an exact quadrature of the kernel (the trace of the Laplacian
    renormalisation of Fatehi & Manzari 2011). ``moment`` is written for the next step;
    an all-ones ``correction`` switches the correction off.
    """
    norm = sigma / (h * h * h)
    inv_h = 1.0 / h
    for a in prange(n_fluid):
        ax = 0.0
        ay = 0.0
        second_moment = 0.0
        ya = pos[a, 1]
        ua = vel[a, 0]
        va = vel[a, 1]
        pa = p_over_rho2[a]
        inv_rho_a = inv_rho[a]
        ca = correction[a]
        for k in range(offsets[a], offsets[a + 1]):
            b = neighbours[k]
            rx, ry, r = separation(pos, a, b, length, height)
            r2 = rx * rx + ry * ry
            q = r * inv_h
            if q >= support or r == 0.0:
                continue
            dwdr = norm * shape_derivative(kcode, q)
            smoothed = r * dwdr / (r2 + eta2)  # r_ab . grad W / (r^2 + eta^2)
            second_moment -= inv_rho[b] * smoothed * r2
            if b < n_fluid:
                scale = 0.5 * (ca + correction[b])
                vx = ua - vel[b, 0]
                vy = va - vel[b, 1]
            else:
                scale = ca
                if morris_walls:
                    depth_a = (half_width - ya) if pos[b, 1] > 0.0 else (ya + half_width)
                    beta = min(beta_max, 1.0 + wall_depth[b - n_fluid] / max(depth_a, 1e-300))
                    vx = beta * ua
                    vy = beta * va
                else:
                    vx = ua - vel[b, 0]
                    vy = va - vel[b, 1]
            pressure = -(pa + p_over_rho2[b]) * dwdr / r
            viscous = scale * nu * (inv_rho_a + inv_rho[b]) * smoothed
            ax += pressure * rx + viscous * vx
            ay += pressure * ry + viscous * vy
            if alpha > 0.0:
                vr = vx * rx + vy * ry
                if vr < 0.0:
                    mu_ab = h * vr / (r2 + 0.01 * h * h)
                    pi_ab = -alpha * c0 * mu_ab * 2.0 / (1.0 / inv_rho_a + 1.0 / inv_rho[b])
                    ax -= pi_ab * dwdr * rx / r
                    ay -= pi_ab * dwdr * ry / r
        acc[a, 0] = force_x + mass * ax
        acc[a, 1] = force_y + mass * ay
        moment[a] = 0.5 * mass * second_moment


@njit(cache=True, inline="always")
def state(a, rho, rho0, c0, gamma, tait, p, inv_rho, p_over_rho2):
    """Pressure from the equation of state and the per-particle factors of the pair loop."""
    p[a] = pressure_from_density(rho[a], rho0, c0, gamma, tait)
    inv_rho[a] = 1.0 / rho[a]
    p_over_rho2[a] = p[a] * inv_rho[a] * inv_rho[a]


@njit(parallel=True, cache=True)
def equation_of_state(rho, n_fluid, rho0, c0, gamma, tait, p, inv_rho, p_over_rho2):
    for a in prange(n_fluid):
        state(a, rho, rho0, c0, gamma, tait, p, inv_rho, p_over_rho2)


@njit(cache=True)
def kick(vel, acc, n_fluid, half_dt):
    for a in range(n_fluid):
        vel[a, 0] += half_dt * acc[a, 0]
        vel[a, 1] += half_dt * acc[a, 1]


@njit(cache=True)
def kick_drift(pos, vel, acc, n_fluid, dt, length, height, half_width, reference):
    """Half kick, full drift and periodic wrap; returns the largest displacement since
    ``reference`` (the positions at the last neighbour-list build)."""
    largest = 0.0
    for a in range(n_fluid):
        vel[a, 0] += 0.5 * dt * acc[a, 0]
        vel[a, 1] += 0.5 * dt * acc[a, 1]
        x = pos[a, 0] + dt * vel[a, 0]
        y = pos[a, 1] + dt * vel[a, 1]
        x -= length * math.floor(x / length)
        if height > 0.0:
            y = (y + half_width) - height * math.floor((y + half_width) / height) - half_width
        pos[a, 0] = x
        pos[a, 1] = y
        dx = minimum_image(x - reference[a, 0], length)
        dy = minimum_image(y - reference[a, 1], height)
        largest = max(largest, dx * dx + dy * dy)
    return math.sqrt(largest)


@njit(cache=True)
def health(pos, vel, rho, n_fluid, rho0, half_width, walls):
    """(non-finite?, max |rho/rho0 - 1|, max speed, fluid particle outside the walls?)."""
    nonfinite = False
    crossed = False
    worst_density = 0.0
    fastest = 0.0
    for a in range(n_fluid):
        speed2 = vel[a, 0] * vel[a, 0] + vel[a, 1] * vel[a, 1]
        if not (math.isfinite(speed2) and math.isfinite(rho[a])
                and math.isfinite(pos[a, 0]) and math.isfinite(pos[a, 1])):
            nonfinite = True
            continue
        worst_density = max(worst_density, abs(rho[a] / rho0 - 1.0))
        fastest = max(fastest, speed2)
        if walls and abs(pos[a, 1]) > half_width:
            crossed = True
    return nonfinite, worst_density, math.sqrt(fastest), crossed
