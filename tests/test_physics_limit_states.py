"""Limit-state margins against hand calculation, symmetry, broadcasting and smoothness (for FORM)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from windsafe_ros.physics._margin_hessian import component_margins_hessian
from windsafe_ros.physics._margin_kernel import (
    angle_slope_bound,
    component_margins_flat,
    component_points,
    component_tables,
)
from windsafe_ros.physics.limit_states import (
    COMPONENTS,
    component_margins,
    margins,
    vehicle_loads,
    wheel_slip_margins,
)
from windsafe_ros.physics.vehicles import Vehicle, VehicleBatch, load_catalogue

G, RHO = 9.81, 1.225
TEST_VEHICLE = Vehicle(name="t", description="round numbers", mass_kg=10000.0, frontal_area_m2=10.0,
                       cg_height_m=2.0, track_m=2.0, wheelbase_m=5.0, cg_to_front_axle_m=2.0,
                       overall_length_m=9.0, front_overhang_m=2.5,  # cg at mid-length: d = 0
                       rolling_resistance=0.01, coefficient_set="high_sided_lorry", assumed_speed_kmh=80.0)


def batch(*vehicles, exposure="flat"):
    return VehicleBatch.from_vehicles(vehicles or [TEST_VEHICLE], exposure)


def test_margins_by_hand_static_crosswind():
    # U = 20 m/s, beta = 90, R = 0: psi = 90: C_D = 0, C_L = 0.75 (1.5 - 0.9 + 0.6) = 0.9, C_S = 5.5, C_R = 2.2,
    # C_Y = cos 360 - 1 = 0, C_P = 7.2 (001 eq. 14e-f), L_M = 2 m, cg at mid-length.  q A = 0.5 * 1.225 * 400 * 10
    qa = 0.5 * RHO * 20.0**2 * 10.0
    w = 10000 * G
    f_l, f_s, m_r, m_p = qa * 0.9, qa * 5.5, qa * 2.0 * 2.2, qa * 2.0 * 7.2
    n = w - f_l
    n_f = (n * 3 - m_p) / 5
    d_n = (f_s * 2.0 + m_r) / 1.0                        # a = 1 m
    x = 0.01 * w                                         # rolling resistance only, no drag at psi = 90
    roll = (n - d_n) / w
    slip = (0.5 * n - math.hypot(f_s, x)) / w
    g_f = (0.5 * n_f - math.hypot(f_s * 3 / 5, x * 3 / 5)) / w   # l_r = 3, L = 5, no yaw moment
    g_r = (0.5 * (n - n_f) - math.hypot(f_s * 2 / 5, x * 2 / 5)) / w
    rot = g_f + g_r - math.hypot(g_f, g_r)
    got = margins(batch(), 20.0, 90.0, 0.5, 0.0, 0.0)[0]
    assert got == pytest.approx([roll, slip, rot], rel=1e-6)
    eta = margins(batch(), 20.0, 90.0, 0.5, 0.0, 0.0, eta_limit=0.9)[0, 0]
    assert eta == pytest.approx((0.9 * n - d_n) / w, rel=1e-6)


def test_margins_by_hand_moving_with_camber():
    # beta = 90, U = 20, R = 20 sqrt(3) m/s: psi = 30 deg, V = 40 m/s, q A = 0.5 * 1.225 * 1600 * 10 = 9800 N
    # 000 eq. 2 at 30 deg: C_D = -1, C_L = 1.2375, C_S = 2.75, C_R = 1.1; 001 eq. 14e-f: C_Y = cos 120 - 1 = -1.5,
    # C_P = 7.2 sin^2 30 = 1.8; moments q A L_M C with L_M = 2 m about mid-length = the cg here
    qa = 0.5 * RHO * 1600 * 10
    r_kmh = 20 * math.sqrt(3) * 3.6
    e = 0.04
    w = 10000 * G
    wn, wt = w / math.sqrt(1 + e * e), w * e / math.sqrt(1 + e * e)
    f_d, f_l, f_s = -qa, qa * 1.2375, qa * 2.75
    m_r, m_y, m_p = qa * 2 * 1.1, qa * 2 * -1.5, qa * 2 * 1.8
    n = wn - f_l
    lat = f_s + wt
    d_n = (lat * 2 + m_r) / 1.0
    x = 0.01 * w - f_d
    n_f = (n * 3 - m_p + f_d * 2) / 5
    n_r = n - n_f
    y_f, y_r = (lat * 3 + m_y) / 5, (lat * 2 - m_y) / 5
    g_f = (0.7 * n_f - math.hypot(y_f, x * 3 / 5)) / w
    g_r = (0.7 * n_r - math.hypot(y_r, x * 2 / 5)) / w
    expect = [(n - d_n) / w, (0.7 * n - math.hypot(lat, x)) / w, g_f + g_r - math.hypot(g_f, g_r)]
    assert margins(batch(), 20.0, 90.0, 0.7, r_kmh, e)[0] == pytest.approx(expect, rel=1e-5)
    ld = vehicle_loads(batch(), 20.0, 90.0, r_kmh, e)
    assert float(ld["yaw_deg"][0]) == pytest.approx(30.0)
    assert float(ld["front_lateral_n"][0]) == pytest.approx(y_f, rel=1e-5)
    wheels = ld["wheel_normal_n"][0]
    assert wheels.sum() == pytest.approx(n, rel=1e-9)
    assert wheels[1] - wheels[0] + wheels[3] - wheels[2] == pytest.approx(d_n, rel=1e-9)


def test_wheel_slip_windward_rear_first():
    # 000 eq. 6 per wheel: the unloaded windward wheels saturate first, and before the whole vehicle slides
    f = wheel_slip_margins(batch(), 18.0, 90.0, 0.5, 60.0, 0.0)[0]
    assert f[0] < f[1] and f[2] < f[3]


def test_broadcast_shape_and_class_axis():
    cat = load_catalogue()
    b = batch(*cat.values())
    u = np.full((8, 2, 12), 15.0)
    m = margins(b, u, np.array([60.0, 120.0])[None, :, None], 0.5, np.linspace(0, 110, 12), 0.01)
    assert m.shape == (8, 2, 12, 3)
    single = margins(batch(cat["coach"]), 15.0, 120.0, 0.5, np.linspace(0, 110, 12)[5], 0.01)
    assert m[3, 1, 5] == pytest.approx(single[0], rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 50.0), st.floats(-400.0, 400.0), st.floats(0.05, 1.0), st.floats(0.0, 130.0),
       st.floats(-0.05, 0.05))
def test_left_right_symmetry(u, beta, mu, r, e):
    b = batch()
    m = margins(b, u, beta, mu, r, e)
    assert margins(b, u, -beta, mu, r, e) == pytest.approx(m, abs=1e-9)
    assert margins(b, u, beta + 360.0, mu, r, e) == pytest.approx(m, abs=1e-7)


def test_margins_fall_with_wind_and_camber():
    u = np.linspace(0.0, 40.0, 81)
    m = margins(batch(), u, 90.0, 0.5, 0.0, 0.0)[0]
    assert np.all(np.diff(m, axis=0) < 0)
    worse = margins(batch(), 20.0, 90.0, 0.5, 60.0, 0.035)[0]
    better = margins(batch(), 20.0, 90.0, 0.5, 60.0, -0.035)[0]
    assert np.all(worse < better)


def test_smooth_in_every_input():
    """Second differences stay O(h^2) on fine grids (no kinks) away from psi = 0 / 180 (see limit_states)."""
    b = batch(load_catalogue()["high_sided_lorry_laden"])
    base = dict(u=18.0, beta=70.0, mu=0.5, r=60.0, e=0.02)
    steps = dict(u=0.05, beta=0.05, mu=0.001, r=0.1, e=0.0005)
    spans = dict(u=(5.0, 35.0), beta=(20.0, 160.0), mu=(0.1, 0.9), r=(0.0, 110.0), e=(-0.045, 0.045))
    for name, (lo, hi) in spans.items():
        h = steps[name]
        x = np.arange(lo, hi, h)
        args = {k: np.full_like(x, v) for k, v in base.items()}
        args[name] = x
        m = margins(b, args["u"][None], args["beta"][None], args["mu"][None],
                    args["r"][None], args["e"][None])[0]
        d1 = np.diff(m, axis=0) / h
        jump = np.max(np.abs(np.diff(d1, axis=0)), axis=0)        # change of slope between neighbouring steps
        scale = np.max(np.abs(d1), axis=0) + 1e-12
        assert np.all(jump / scale < 0.02), (name, jump / scale)


def test_fast_kernel_agrees_with_the_readable_margins_on_random_inputs():
    """The production kernel (`_margin_kernel.component_margins_flat`, hand-expanded per-cell cubics) against
    `component_margins`, written from the loads of `vehicle_loads`; and rotation's margin is the smooth min."""
    cat = load_catalogue()
    b = batch(cat["high_sided_lorry_laden"], cat["car"], cat["coach"], cat["high_sided_lorry_empty"])
    rng = np.random.default_rng(5)
    shape = (4, 200)
    u, beta, mu = rng.uniform(0, 40, shape), rng.uniform(-360, 360, shape), rng.uniform(0.05, 0.95, shape)
    r, e = rng.uniform(0, 130, shape), rng.uniform(-0.05, 0.05, shape)
    readable = component_margins(b, u, beta, mu, r, e, eta_limit=0.9)
    pts_shape, row, x = component_points(b, (u, beta, mu, r, e))
    fast = component_margins_flat(component_tables(b, 0.9), row, x).reshape(pts_shape + (len(COMPONENTS),))
    np.testing.assert_allclose(fast, readable, rtol=1e-9, atol=1e-12)
    m = margins(b, u, beta, mu, r, e, eta_limit=0.9)
    np.testing.assert_array_equal(m[..., :2], readable[..., :2])
    np.testing.assert_array_equal(np.sign(m[..., 2]), np.sign(np.minimum(readable[..., 2], readable[..., 3])))
    assert COMPONENTS[2:] == ("rotation_front", "rotation_rear")


def test_analytic_gradient_matches_central_differences():
    cat = load_catalogue()
    b = batch(*(cat[n] for n in ("high_sided_lorry_laden", "luton_van", "car_with_caravan")))
    tables = component_tables(b, 0.95)
    rng = np.random.default_rng(9)
    n = 600
    x = np.stack([rng.uniform(2, 40, n), rng.uniform(5, 175, n), rng.uniform(0.1, 0.9, n), rng.uniform(0, 120, n),
                  rng.uniform(-0.04, 0.04, n)], -1)
    row = rng.integers(0, 3, n) * 4 + rng.integers(0, 4, n)
    g, grad = component_margins_flat(tables, row, x, gradient=True)
    np.testing.assert_allclose(g, component_margins_flat(tables, row, x), rtol=0, atol=0)
    h = np.array([1e-5, 1e-5, 1e-6, 1e-5, 1e-7])
    fd = np.stack([(component_margins_flat(tables, row, x + h[j] * np.eye(5)[j])
                    - component_margins_flat(tables, row, x - h[j] * np.eye(5)[j])) / (2 * h[j]) for j in range(5)],
                  -1)
    for j in range(5):  # per variable: their scales differ by orders of magnitude
        np.testing.assert_allclose(grad[:, j], fd[:, j], rtol=1e-5, atol=1e-7 * np.abs(fd[:, j]).max())
    assert np.all(grad[row % 4 == 0, 2] == 0.0)  # rollover does not depend on friction
    g_u, slope, turn = component_margins_flat(tables, row, x, gradient="speed")  # critical's slopes alone
    np.testing.assert_allclose(np.stack([g_u, slope, turn]), np.stack([g, grad[:, 0], grad[:, 1]]), rtol=0, atol=0)


def test_the_angle_slope_bound_holds_at_every_angle_and_over_a_turn():
    """`_margin_kernel.angle_slope_bound` (the warm bracket check's licence to skip a grid point) is never below
    |dg/d angle| of the analytic gradient, nor below a margin's change over a turn divided by the turn, at random
    points of every class and component, head to tail winds; and it is not vacuous (within 10x of the slope for
    most points)."""
    cat = load_catalogue()
    b = batch(*(cat[n] for n in ("high_sided_lorry_empty", "coach", "car_with_caravan", "motorhome")))
    tables = component_tables(b, 1.0)
    rng = np.random.default_rng(13)
    n = 20000
    x = np.stack([rng.uniform(0, 80, n), rng.uniform(-360, 360, n), rng.uniform(0.05, 0.95, n),
                  rng.uniform(0, 130, n), rng.uniform(-0.05, 0.05, n)], -1)
    row = rng.integers(0, 4, n) * 4 + rng.integers(0, 4, n)
    c0, c1 = angle_slope_bound(tables, row, x)
    bound = x[:, 0] * (c0 + c1 * x[:, 0])
    g, grad = component_margins_flat(tables, row, x, gradient=True)
    assert np.all(np.abs(grad[:, 1]) <= bound)
    for turn in (0.5, 3.0, 14.0):
        turned = x + turn * np.eye(5)[1]
        assert np.all(np.abs(component_margins_flat(tables, row, turned) - g) <= bound * turn)
    assert np.median(np.abs(grad[:, 1]) / bound) > 0.1


def test_analytic_hessian_matches_central_differences_of_the_gradient():
    """`_margin_hessian.component_margins_hessian` (the curvature correction's Hessian, worked by hand) against
    central differences of the analytic gradient, with the same g and gradient as the kernel; a clipped (negative)
    vehicle speed has no curvature in R."""
    cat = load_catalogue()
    b = batch(*(cat[n] for n in ("high_sided_lorry_empty", "coach", "car")))
    tables = component_tables(b, 1.0)
    rng = np.random.default_rng(11)
    n = 600
    x = np.stack([rng.uniform(2, 40, n), rng.uniform(-350, 350, n), rng.uniform(0.1, 0.9, n),
                  rng.uniform(-10, 120, n), rng.uniform(-0.05, 0.05, n)], -1)
    row = rng.integers(0, 3, n) * 4 + rng.integers(0, 4, n)
    g, grad, hess = component_margins_hessian(tables, row, x)
    g0, grad0 = component_margins_flat(tables, row, x, gradient=True, clip_speeds=True)
    np.testing.assert_array_equal(g, g0)
    np.testing.assert_allclose(grad.T, grad0, rtol=1e-12, atol=1e-15)
    h = np.array([1e-4, 1e-4, 1e-6, 1e-4, 1e-6])
    for j in range(5):
        step = h[j] * np.eye(5)[j]
        fd = (component_margins_flat(tables, row, x + step, gradient=True, clip_speeds=True)[1]
              - component_margins_flat(tables, row, x - step, gradient=True, clip_speeds=True)[1]).T / (2 * h[j])
        scale = np.abs(fd).max(axis=1, keepdims=True)  # per variable: their scales differ by orders of magnitude
        assert np.all(np.abs(hess[:, j] - fd) <= 1e-5 * np.abs(fd) + 1e-7 * scale)
    np.testing.assert_allclose(hess, hess.transpose(1, 0, 2), rtol=1e-12, atol=1e-15)
    assert np.all(hess[3, :, x[:, 3] < 0.0] == 0.0)
