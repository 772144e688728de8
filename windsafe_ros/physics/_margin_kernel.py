"""The fast kernel behind `limit_states`: every component margin in one gather and one formula, with its gradient.

The production path of FORM, the critical wind speeds and the sampling checks. The margins of `limit_states`
(written from the loads, readable) are the reference: `tests/test_physics_limit_states.py` checks that both agree
on random inputs, and that the analytic gradient here matches central differences.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple
from weakref import WeakKeyDictionary

import numpy as np

from windsafe_ros.physics.kinematics import KMH_TO_MPS
from windsafe_ros.physics.modes import COMPONENTS
from windsafe_ros.physics.reliability.transform import ONE, TINY, TWO, ZERO, constant
from windsafe_ros.physics.vehicles import VehicleBatch

RHO_AIR_KG_M3 = 1.225
G_MPS2 = 9.81
_DEG = np.pi / 180.0
#: the kernel's own constants as 0-d arrays (`transform.ZERO`: numpy 2's Python-float operations cost more)
_DEG_A, _KMH_A = constant(_DEG), constant(KMH_TO_MPS)


@dataclass(frozen=True, eq=False)
class ComponentTables:
    """Per class and component, the yaw functions and constants of the unified margin form (module docstring).

    cells: (12, n_class * 4 * n_cell), for each yaw cell (a column) the cubic coefficients c3, c2, c1, c0 (in
    that order, each for k_N, k_Y, k_X) of t in [0, 1] across the cell; cells_slopes (24, ..) the same with the
    coefficients of the slopes dk/dt after those of each power, so that one Horner pass gives the k and their
    slopes (column-wise: a gather of the cells of n points is (24, n), every Horner operation runs along n);
    params: (n_class * 4, 6) columns k_q, n_c, n_e, y_c, x_0, w_mu. Row of a problem = class * 4 + component.
    k_bounds: (6, n_class * 4) bounds over every yaw angle of |k_N|, |k_Y|, |k_X| and of |dk/dpsi| (per rad) of
    each, from the cells' coefficients (|c3 t^3 + c2 t^2 + c1 t + c0| <= sum |c| on t in [0, 1]):
    `angle_slope_bound` needs them.
    """

    cells: np.ndarray
    cells_slopes: np.ndarray
    params: np.ndarray
    n_cell: int
    step_deg: float
    k_bounds: np.ndarray

    @property
    def params_t(self) -> np.ndarray:
        """params transposed (6, n_class * 4): a column gather gives contiguous rows per constant."""
        return self._params_t

    def __post_init__(self):
        object.__setattr__(self, "_params_t", np.ascontiguousarray(self.params.T))
        # the yaw's scale to grid steps, its last cell, the cells per row, the slope per rad: 0-d (`transform.ZERO`)
        object.__setattr__(self, "yaw_steps", constant(1.0 / (_DEG * self.step_deg)))
        object.__setattr__(self, "last_cell", constant(self.n_cell - 1.0))
        cells = np.array(self.n_cell, dtype=np.intp)
        cells.flags.writeable = False
        object.__setattr__(self, "cells_per_row", cells)
        object.__setattr__(self, "per_rad", constant(1.0 / (self.step_deg * _DEG)))


_TABLES: WeakKeyDictionary = WeakKeyDictionary()


def component_tables(batch: VehicleBatch, eta_limit: float = 1.0) -> ComponentTables:
    """The tables of `component_margins_flat` for a batch and load-transfer limit (built once, then cached).

    Each limit state of COMPONENTS is written, per unit weight W, as g = m N - hypot(Y, X) with
    N = cos(theta) (n_c + n_e e) + q k_N(psi),  Y = y_c e cos(theta) + q k_Y(psi),  X = x_0 + q k_X(psi),
    m = mu where w_mu = 1, else 1, and q = k_q V^2 = rho A V^2 / (2 m g); the k are fixed linear combinations of the six
    coefficients (their cubic cells combine the same way), so every component costs one gather and one formula:
      rollover        k_N = -(eta C_L + h/a (C_S + C_R)), k_Y = k_X = 0, n_c = eta, n_e = -h/a, w_mu = 0
      sideslip        k_N = -C_L, k_Y = C_S, k_X = -C_D, n_c = y_c = 1, x_0 = f_R
      rotation_front  k_N = (h C_D - L_M C_P - (l_r + d) C_L)/L, k_Y = ((l_r + d) C_S + L_M C_Y)/L,
                      k_X = -C_D l_r/L, n_c = y_c = l_r/L
      rotation_rear   k_N = (L_M C_P - h C_D - (l_f - d) C_L)/L, k_Y = ((l_f - d) C_S - L_M C_Y)/L,
                      k_X = -C_D l_f/L, n_c = y_c = l_f/L
    (x_0 = f_R n_c for the axles; d = moment centre ahead of the cg, L_M = moment reference length). This is the
    algebra of the loads above with N, Y, X divided by W.
    """
    cache = _TABLES.setdefault(batch, {})
    key = float(eta_limit)
    if key in cache:
        return cache[key]
    nc_ = batch.n_class
    h, a = batch.cg_height_m, 0.5 * batch.track_m
    wb, lf = batch.wheelbase_m, batch.cg_to_front_axle_m
    lr = wb - lf
    lm, d = batch.moment_reference_length_m, batch.moment_centre_ahead_of_cg_m
    f_r = batch.rolling_resistance
    eta = key
    cd, cl, cs, cr, cy, cp = range(6)
    w = np.zeros((nc_, 4, 3, 6))  # class, component, (k_N, k_Y, k_X), coefficient
    w[:, 0, 0, cl], w[:, 0, 0, cs], w[:, 0, 0, cr] = -eta, -h / a, -h / a
    w[:, 1, 0, cl], w[:, 1, 1, cs], w[:, 1, 2, cd] = -1.0, 1.0, -1.0
    for comp, near, sign in ((2, lr, 1.0), (3, lf, -1.0)):
        w[:, comp, 0, cd], w[:, comp, 0, cp] = sign * h / wb, -sign * lm / wb
        w[:, comp, 0, cl] = -(near + sign * d) / wb
        w[:, comp, 1, cs], w[:, comp, 1, cy] = (near + sign * d) / wb, sign * lm / wb
        w[:, comp, 2, cd] = -near / wb
    cells = batch.coeff_cells
    comb = np.einsum("cpkj,cjgq->cpgkq", w, cells)  # (class, component, cell, k, poly)
    n_cell = cells.shape[-2]
    one = np.ones(nc_)
    k_q = 0.5 * RHO_AIR_KG_M3 * batch.frontal_area_m2 / (batch.mass_kg * G_MPS2)
    params = np.stack([
        np.stack([k_q, eta * one, -h / a, 0 * one, 0 * one, 0 * one], -1),
        np.stack([k_q, one, 0 * one, one, f_r, one], -1),
        np.stack([k_q, lr / wb, 0 * one, lr / wb, f_r * lr / wb, one], -1),
        np.stack([k_q, lf / wb, 0 * one, lf / wb, f_r * lf / wb, one], -1),
    ], axis=1).reshape(nc_ * 4, 6)
    slope = np.zeros_like(comb)  # dk/dt = c1 + 2 c2 t + 3 c3 t^2, as a cubic with c3 = 0
    slope[..., :3] = comb[..., 1:] * np.array([1.0, 2.0, 3.0])
    both = np.concatenate([comb, slope], axis=-2)  # (class, component, cell, k then dk/dt, poly c0..c3)
    cells_rev = both[..., ::-1].transpose(0, 1, 2, 4, 3)  # (class, component, cell, poly c3..c0, k and dk/dt)
    step_deg = float(batch.yaw_grid_deg[1] - batch.yaw_grid_deg[0])
    bounds = np.abs(cells_rev).sum(axis=-2).max(axis=-2).reshape(nc_ * 4, 6)  # max over cells of sum |c|
    bounds[:, 3:] /= step_deg * _DEG  # dk/dt per grid step -> dk/dpsi per rad
    out = ComponentTables(np.ascontiguousarray(cells_rev[..., :3].reshape(nc_ * 4 * n_cell, 12).T),
                          np.ascontiguousarray(cells_rev.reshape(nc_ * 4 * n_cell, 24).T), np.ascontiguousarray(params),
                          n_cell, step_deg, np.ascontiguousarray(bounds.T))
    cache[key] = out
    return out


class MarginTerms(NamedTuple):
    """The intermediate values of one evaluation of the margins (points column-wise), which the gradient here and
    the Hessian in `_margin_hessian` differentiate: speeds (clipped if asked), the gathered cubic cells ``c``
    (4, 3 or 6, n) at ``t`` in their cell, the k (and dk/dt) ``kk``, the force terms N, Y, X and g."""

    u: np.ndarray
    cb: np.ndarray
    sb: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    v2: np.ndarray
    params: np.ndarray  # (6, n): k_q, n_c, n_e, y_c, x_0, w_mu
    q: np.ndarray
    t: np.ndarray
    c: np.ndarray
    kk: np.ndarray
    ct: np.ndarray
    nn: np.ndarray
    yy: np.ndarray
    xx: np.ndarray
    hyp: np.ndarray
    m: np.ndarray
    g: np.ndarray


def angle_trig(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos b, sin b) of the relative angles of points x (n, 5), as `margin_terms` computes them: a caller that
    evaluates the same angles at several wind speeds (`critical`'s Newton steps) passes them as ``trig``."""
    b = x[:, 1] * _DEG_A
    return np.cos(b), np.sin(b)


def margin_terms(tables: ComponentTables, row: np.ndarray, x: np.ndarray, *, slopes: bool,
                 clip_speeds: bool, trig: tuple[np.ndarray, np.ndarray] | None = None) -> MarginTerms:
    """One pass of the unified margin form (module docstring) for rows ``row`` at points x (n, 5); ``slopes``
    gathers the cells' dk/dt coefficients too (for derivatives); ``trig``: `angle_trig` of x, if known."""
    xt = x.T
    u, mu, r_kmh, e = xt[0], xt[2], xt[3], xt[4]
    if clip_speeds:
        u, r_kmh = np.maximum(u, ZERO), np.maximum(r_kmh, ZERO)
    cb, sb = angle_trig(x) if trig is None else trig
    vx = r_kmh * _KMH_A + u * cb
    vy = np.abs(u * sb)
    v2 = vx * vx + vy * vy
    yaw = np.arctan2(vy, vx) * tables.yaw_steps  # in grid steps
    params = np.take(tables.params_t, row, axis=1)  # take: contiguous rows, no fancy index
    k_q, n_c, n_e, y_c, x_0, w_mu = params
    q = k_q * v2
    i = np.fmin(yaw, tables.last_cell).astype(np.intp)  # NaN -> last cell, and stays NaN through t
    t = yaw - i
    cell = row * tables.cells_per_row + i
    # per point (column): c3, c2, c1, c0 of k_N, k_Y, k_X (and of their slopes for derivatives)
    c = np.take(tables.cells_slopes if slopes else tables.cells, cell, axis=1).reshape(4, 6 if slopes else 3, -1)
    kk = ((c[0] * t + c[1]) * t + c[2]) * t + c[3]  # (3 or 6, n): k_N, k_Y, k_X (, dk/dt per step)
    ct = ONE / np.sqrt(ONE + e * e)
    nn = ct * (n_c + n_e * e) + q * kk[0]
    yy = y_c * e * ct + q * kk[1]
    xx = x_0 + q * kk[2]
    hyp = np.hypot(yy, xx)
    m = np.where(w_mu > ZERO, mu, ONE)  # rollover does not use friction (and ignores a NaN there)
    return MarginTerms(u, cb, sb, vx, vy, v2, params, q, t, c, kk, ct, nn, yy, xx, hyp, m, m * nn - hyp)


def component_margins_flat(tables: ComponentTables, row: np.ndarray, x: np.ndarray, *,
                           gradient: bool | Literal["speed"] = False, clip_speeds: bool = False,
                           trig: tuple[np.ndarray, np.ndarray] | None = None):
    """Margin of one limit state per row (positive = safe, per unit weight) and optionally its gradient in x.

    row (n,) = class index * 4 + index into COMPONENTS; x (n, 5) = U (m/s, >= 0 for the gradient), relative
    angle (deg), mu, R (km/h), e. Returns g (n,), or (g, dg/dx (n, 5)) with the chain rule through V, psi and the
    cubic yaw cells worked by hand (module docstring, `component_tables`): one pass, no finite differences;
    ``gradient="speed"``: (g, dg/dU (n,), dg/d angle (n,), per deg) alone, the slopes of `critical`'s Newton
    steps and of its warm start's turn (the same values as the full gradient's).
    ``clip_speeds``: U and R below 0 count as 0 (a sampled normal variable), with zero slope there; an angle
    needs no folding (the margins are even and 360-periodic in it). ``trig``: `angle_trig` of x, if known.
    """
    w = margin_terms(tables, row, x, slopes=gradient, clip_speeds=clip_speeds, trig=trig)
    if not gradient:
        return w.g
    k_q, n_c, n_e, y_c, _, w_mu = w.params
    kk, m, cb, sb, vx, vy = w.kk, w.m, w.cb, w.sb, w.vx, w.vy
    inv_h = ONE / np.maximum(w.hyp, TINY)
    ey, ex = w.yy * inv_h, w.xx * inv_h  # d hypot / d(Y, X)
    g_q = m * kk[0] - ey * kk[1] - ex * kk[2]
    g_psi = (w.q * tables.per_rad) * (m * kk[3] - ey * kk[4] - ex * kk[5])  # per rad
    # through (Vx, Vy): q = k_q (Vx^2 + Vy^2), psi = atan2(Vy, Vx)
    kq2 = TWO * k_q * g_q
    gp = g_psi / np.maximum(w.v2, TINY)
    g_vx = kq2 * vx - gp * vy
    g_vy = kq2 * vy + gp * vx
    dg_du = g_vx * cb + g_vy * np.abs(sb)  # dVx/dU = cos b, dVy/dU = |sin b| (U >= 0)
    dg_db = (w.u * _DEG_A) * (g_vy * (cb * np.sign(sb)) - g_vx * sb)  # dVy/db = U cos b sign(sin b)
    if gradient == "speed":
        if clip_speeds:
            dg_du *= x[:, 0] > ZERO
        return w.g, dg_du, dg_db
    e = x[:, 4]
    grad = np.empty((5, x.shape[0]))
    grad[0] = dg_du
    grad[1] = dg_db
    grad[2] = w_mu * w.nn
    grad[3] = g_vx * _KMH_A
    grad[4] = (w.ct * w.ct * w.ct) * (m * (n_e - n_c * e) - ey * y_c)
    if clip_speeds:
        grad[0] *= x[:, 0] > ZERO
        grad[3] *= x[:, 3] > ZERO
    return w.g, grad.T


def angle_slope_bound(tables: ComponentTables, row: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(c0, c1) per point of x (n, 5): at wind speed U, with mu, R of x, |dg/d angle| (per deg) of
    `component_margins_flat` is at most U (c0 + c1 U) at every relative angle: how far a margin can move when only
    the wind turns (`critical`'s warm bracket check), for any U of the same row, R, mu.

    With V_x = R + U cos b, V_y = U |sin b|: |dq/db| = 2 k_q R U |sin b| <= 2 k_q R U and
    q |dpsi/db| = k_q U |R cos b + U| <= k_q U (R + U), so each force term f = N, Y, X moves at most
    K_f 2 k_q R U + K'_f k_q U (R + U) per rad (K, K' the tables' bounds of |k_f|, |dk_f/dpsi|), and
    g = m N - hypot(Y, X) at most |m| dN + dY + dX (the hypot is 1-Lipschitz; n_c, n_e, y_c, x_0 do not turn)."""
    k_q, w_mu = np.take(tables.params_t[[0, 5]], row, axis=1)
    kb = np.take(tables.k_bounds, row, axis=1)
    r = np.abs(x[:, 3]) * KMH_TO_MPS
    m = np.where(w_mu > 0.0, np.abs(x[:, 2]), 1.0)
    k0, k1 = m * kb[0] + kb[1] + kb[2], m * kb[3] + kb[4] + kb[5]
    c1 = (k_q * _DEG) * k1
    return r * ((k_q * _DEG) * 2.0 * k0 + c1), c1


def component_points(batch: VehicleBatch, inputs) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    """The rows of `component_margins_flat` for every point and limit state of COMPONENTS: (shape, row (n*4,),
    x (n*4, 5)), inputs broadcast against the class axis (shape = the broadcast shape), point-major."""
    arrays = [np.asarray(v, dtype=float) for v in inputs]
    nd = max(1, *(v.ndim for v in arrays))
    shape = np.broadcast_shapes((batch.n_class,) + (1,) * (nd - 1), *(v.shape for v in arrays))
    x = np.empty(shape + (5,))
    for j, v in enumerate(arrays):
        x[..., j] = v
    x = x.reshape(-1, 5)
    n_comp = len(COMPONENTS)
    cls = np.repeat(np.arange(batch.n_class), x.shape[0] // batch.n_class)
    row = (cls[:, None] * n_comp + np.arange(n_comp)).reshape(-1)
    return shape, row, np.repeat(x, n_comp, axis=0)


