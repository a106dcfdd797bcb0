"""Agent dynamics (abm/coverage/kernels/dynamics.py) against standard results: the
spring-mass Lyapunov function (non-increasing between topology switches), the
two- and three-relay equilibria and the force balance against scipy.optimize.root;
the bicycle's circle and the servo's exponential; manipulability against the SVD."""

import math

import numpy as np
import pytest
from scipy.optimize import root

from heteroswarm.abm.coverage.config import load_config
from heteroswarm.abm.coverage.kernels.dynamics import (
    arm_jacobian,
    best_arm,
    bicycle_arc,
    manipulability,
    planar_to_bicycle,
    servo,
    spring_accel,
    spring_energy,
)
from heteroswarm.abm.coverage.kernels.graph import gabriel_brute
from heteroswarm.abm.coverage.world import build_world

REST = 20.0


def csr(adj):
    start = np.concatenate([[0], np.cumsum(adj.sum(axis=1))]).astype(np.int64)
    items = np.concatenate([np.flatnonzero(row) for row in adj]).astype(np.int64)
    return start, items


def accel(state, adj, kappa, delta, a, c):
    n = len(state) // 4
    px, py, vx, vy = state[:n], state[n:2 * n], state[2 * n:3 * n], state[3 * n:]
    start, items = csr(adj)
    out = np.array([spring_accel(i, px, py, vx, vy, start, items, n, kappa, delta, a, c[0], c[1], REST)
                    for i in range(n)])
    return np.concatenate([vx, vy, out[:, 0], out[:, 1]])


def rk4(state, adj, dt, *args):
    k1 = accel(state, adj, *args)
    k2 = accel(state + 0.5 * dt * k1, adj, *args)
    k3 = accel(state + 0.5 * dt * k2, adj, *args)
    k4 = accel(state + dt * k3, adj, *args)
    return state + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def energy(state, adj, kappa, a, c):
    n = len(state) // 4
    start, items = csr(adj)
    return spring_energy(state[:n], state[n:2 * n], state[2 * n:3 * n], state[3 * n:], n, start,
                         items, kappa, a, c[0], c[1], REST)


@pytest.mark.parametrize("seed", range(3))
def test_spring_energy_never_rises_between_topology_switches(seed):
    """dE/dt = -delta sum |v|^2 for a fixed Gabriel topology (RK4, dt = 0.01 s)."""
    rng = np.random.default_rng(seed)
    n = 6
    state = np.concatenate([rng.uniform(0, 40, 2 * n), rng.normal(0, 1, 2 * n)])
    kappa, delta, a, c = 1.0, 0.5, 0.01, (50.0, 50.0)
    adj = gabriel_brute(state[:n].copy(), state[n:2 * n].copy(), 1e9)
    e = energy(state, adj, kappa, a, c)
    dissipated = 0.0
    for _ in range(2000):
        v2 = np.sum(state[2 * n:] ** 2)
        state = rk4(state, adj, 0.01, kappa, delta, a, c)
        e_new = energy(state, adj, kappa, a, c)
        assert e_new <= e + 1e-9 * max(1.0, abs(e))
        # and at the rate -delta sum |v|^2 (to the integrator's order)
        assert e - e_new == pytest.approx(delta * 0.01 * 0.5 * (v2 + np.sum(state[2 * n:] ** 2)),
                                          rel=2e-2, abs=1e-9)
        dissipated += e - e_new
        new_adj = gabriel_brute(state[:n].copy(), state[n:2 * n].copy(), 1e9)
        if not np.array_equal(new_adj, adj):
            adj = new_adj
            e_new = energy(state, adj, kappa, a, c)  # E may jump at a switch
        e = e_new
    assert dissipated > 0.0


def settle(state, adj_fn, steps=6000, dt=0.02, kappa=1.0, delta=2.0, a=0.0, c=(0.0, 0.0)):
    n = len(state) // 4
    for _ in range(steps):
        adj = adj_fn(state[:n], state[n:2 * n])
        state = rk4(state, adj, dt, kappa, delta, a, c)
    return state


def gabriel_of(px, py):
    return gabriel_brute(px.copy(), py.copy(), 1e9)


def test_two_relays_settle_at_the_rest_length():
    s = settle(np.array([0.0, 7.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0]), gabriel_of)
    assert math.hypot(s[1] - s[0], s[3] - s[2]) == pytest.approx(REST, abs=1e-6)


def test_three_relays_from_a_triangle_settle_equilateral_with_side_r_eps():
    s = settle(np.array([0.0, 9.0, 3.0, 0.0, 1.0, 8.0, 0, 0, 0, 0, 0, 0], float), gabriel_of)
    p = np.column_stack([s[:3], s[3:6]])
    sides = [np.linalg.norm(p[i] - p[j]) for i, j in ((0, 1), (1, 2), (0, 2))]
    assert sides == pytest.approx([REST] * 3, abs=1e-6)


def test_equilibrium_with_attraction_matches_scipy_root():
    """A > 0 compresses the springs; the fixed point solves sum of forces = 0."""
    a, c = 0.5, (30.0, 10.0)
    adj = np.array([[0, 1, 1], [1, 0, 1], [1, 1, 0]], bool)
    s = settle(np.array([0.0, 18.0, 9.0, 0.0, 0.0, 15.0, 0, 0, 0, 0, 0, 0], float),
               lambda px, py: adj, steps=8000, a=a, c=c)

    def force(xy):
        st = np.concatenate([xy, np.zeros(6)])
        return accel(st, adj, 1.0, 2.0, a, c)[6:]

    sol = root(force, np.array([0.0, 18.0, 9.0, 0.0, 0.0, 15.0]), tol=1e-12)
    assert sol.success
    p = s[:6]
    # same shape (rotation about c is free): compare pairwise distances and distances to c
    def shape(v):
        q = np.column_stack([v[:3], v[3:]])
        return sorted([np.linalg.norm(q[i] - q[j]) for i, j in ((0, 1), (1, 2), (0, 2))]
                      + [np.linalg.norm(q[i] - c) for i in range(3)])
    assert shape(p) == pytest.approx(shape(sol.x), abs=1e-6)
    assert np.linalg.norm(force(p)) < 1e-8


def test_two_relays_in_the_running_kernel_spread_to_the_rest_length():
    """End to end: no ground agents, A = 0, the relays' own springs and damping."""
    cfg = load_config(None, {"team.relays": 2, "team.sensors": 0, "team.manipulators": 0,
                             "gains.target_attraction": 0.0, "duration_s": 60.0,
                             "evader.enabled": False, "base.x_m": 50.0, "base.y_m": 30.0})
    w = build_world(cfg, 0, initial={"positions": [[45.0, 50.0], [55.0, 50.0]]})
    w.run()
    gap = math.hypot(*(w.af[0, :2] - w.af[1, :2]))
    assert gap == pytest.approx(REST, abs=0.05)
    assert w.counters[0] == 0


@pytest.mark.parametrize("gamma,v", [(0.3, 2.0), (-0.5, 1.0), (0.6, -1.5)])
def test_bicycle_with_constant_steering_drives_a_circle(gamma, v):
    """Radius L / tan(gamma), period 2 pi L / (|v| tan|gamma|)."""
    L, dt = 0.3, 0.01
    radius = L / abs(math.tan(gamma))
    period = 2 * math.pi * L / (abs(v) * math.tan(abs(gamma)))
    x, y, th = 1.0, 2.0, 0.4
    ct, st = math.cos(th), math.sin(th)
    side = math.copysign(1.0, math.tan(gamma))  # centre at x + (L / tan gamma) (-sin th, cos th)
    cx, cy = x - side * radius * math.sin(th), y + side * radius * math.cos(th)
    steps = round(period / dt)
    for _ in range(steps):
        x, y, th, ct, st = bicycle_arc(x, y, th, ct, st, v, gamma, L, dt)
        assert math.hypot(x - cx, y - cy) == pytest.approx(radius, abs=1e-9)
        assert ct == math.cos(th) and st == math.sin(th)
    # a whole period brings it back (to the rounding of the step count)
    err = abs(steps * dt - period) * abs(v)
    assert math.hypot(x - 1.0, y - 2.0) <= err + 1e-9


def test_servo_follows_the_first_order_exponential_and_its_clip():
    lam, dt, gd = 5.0, 0.1, 0.4
    g = -0.2
    for k in range(1, 30):
        g = servo(g, gd, lam, dt, 0.61)
        assert g == pytest.approx(gd + (-0.2 - gd) * math.exp(-lam * dt * k), abs=1e-12)
    assert servo(0.0, 2.0, 50.0, 1.0, 0.61) == 0.61


def test_steering_map_turns_the_car_toward_the_wanted_direction():
    """Closed loop of the map and the exact bicycle: the heading converges to atan2(w)."""
    L, dt, gmax = 0.3, 0.05, 0.61
    x = y = 0.0
    th, gam = 0.0, 0.0
    want = 2.5  # rad
    for _ in range(400):
        v, gd = planar_to_bicycle(math.cos(want), math.sin(want), th, 1.0, L, 2.0, gmax)
        assert abs(gd) <= gmax and abs(v) <= 1.0
        x, y, th, _, _ = bicycle_arc(x, y, th, math.cos(th), math.sin(th), v, gam, L, dt)
        gam = servo(gam, gd, 5.0, dt, gmax)
    assert abs(math.remainder(th - want, 2 * math.pi)) < 0.05
    assert planar_to_bicycle(0.0, 0.0, 1.0, 1.0, L, 2.0, gmax) == (0.0, 0.0)
    # a goal straight behind: turn round at the lowest speed, full lock
    v, gd = planar_to_bicycle(-1.0, 0.0, 0.0, 1.0, L, 2.0, gmax)
    assert v == pytest.approx(0.3) and abs(gd) == gmax


@pytest.mark.parametrize("seed", range(5))
def test_manipulability_is_the_product_of_the_jacobians_singular_values(seed):
    rng = np.random.default_rng(seed)
    l1, l2 = rng.uniform(0.1, 1.0, 2)
    for t1, t2 in rng.uniform(-math.pi, math.pi, (20, 2)):
        jac = np.array(arm_jacobian(l1, l2, t1, t2)).reshape(2, 2)
        sv = np.linalg.svd(jac, compute_uv=False)
        assert manipulability(l1, l2, t2) == pytest.approx(np.prod(sv), abs=1e-12)
        assert manipulability(l1, l2, t2) == pytest.approx(abs(np.linalg.det(jac)), abs=1e-12)


def test_best_arm_maximises_manipulability_and_puts_the_end_effector_ahead():
    l1, l2 = 0.4, 0.3
    t1, t2, reach = best_arm(l1, l2)
    grid = np.linspace(-math.pi, math.pi, 20001)
    mu = [manipulability(l1, l2, t) for t in grid]
    assert abs(abs(grid[int(np.argmax(mu))]) - math.pi / 2) < 1e-3
    assert t2 == pytest.approx(math.pi / 2)
    ex = l1 * math.cos(t1) + l2 * math.cos(t1 + t2)
    ey = l1 * math.sin(t1) + l2 * math.sin(t1 + t2)
    assert ey == pytest.approx(0.0, abs=1e-12) and ex == pytest.approx(reach)
    assert reach == pytest.approx(math.hypot(l1, l2))
