"""Critical wind speed per accident mode: the lowest U at which a limit-state margin reaches zero (Snæbjörnsson et al.
2007, eq. 7b).

U_crit is implicit because the yaw angle psi depends on U (Oliva Quecedo et al. (n.d.), eq. 12), so it is found by
vectorised root finding
in U for every problem at once: a scan on a fixed grid 0..cap brackets the first sign change of each mode's margin,
then Illinois (modified regula falsi) iterations, always keeping the bracket, refine it. U_crit is 0 where the
margin is already negative at U = 0 and +inf where no U up to the cap reaches the limit. A crossing that enters
and leaves the unsafe side within one grid cell (cap / (SCAN_POINTS - 1), 4 m/s by default) would be missed;
margins are linear in q at fixed psi and vary slowly with psi, so this does not happen for the built-in classes.

Warm start (`component_critical_speeds` with ``start``, the last tick's roots, `physics.warm`): safeguarded Newton
from the last root on the analytic slope dg/dU (the gust check's: one root per angle offset and component,
`gust_component_critical_speeds`), then a bracket check in the same terms as the scan's: the margin
is positive at every scan grid point below the root and changes sign within WARM_BRACKET_MPS of it (between the
last Newton step's start, evaluated already, and one more point), so the root is the first crossing the scan
would bracket. A grid point needs no evaluation where a lower bound of its margin is positive: the last tick's
margin there (evaluated, or itself such a bound) minus the most the margin can move over the wind's turn since
(`_margin_kernel.angle_slope_bound`, a Lipschitz bound in the angle; speeds, friction and camber are the
memory's own). A row whose Newton steps leave (0, cap), meet a slope >= 0, do not converge in NEWTON_ITERATIONS
or fail the check is solved cold (the scan), as is every row without a finite start.
"""

from __future__ import annotations

import numpy as np

from windsafe_ros.physics import modes
from windsafe_ros.physics._margin_kernel import (
    angle_slope_bound,
    angle_trig,
    component_margins_flat,
    component_points,
    component_tables,
)
from windsafe_ros.physics.modes import COMPONENTS
from windsafe_ros.physics.reliability.transform import last_axis
from windsafe_ros.physics.vehicles import VehicleBatch

SCAN_POINTS = 21
ILLINOIS_ITERATIONS = 30
TOLERANCE_MPS = 1e-6
NEWTON_ITERATIONS = 8
#: a warm row stops after a Newton step this short (m/s): convergence is quadratic, so the root then lies within
#: ~|g''/2g'| 1e-6 ~ 1e-7 m/s of the step's end (the bracket check bounds it by WARM_BRACKET_MPS whatever g'' is),
#: one slope evaluation fewer than stepping on to TOLERANCE_MPS
NEWTON_STOP_MPS = 1e-3
#: a warm root must have the margin > 0 this far below it and <= 0 this far above it (m/s)
WARM_BRACKET_MPS = 1e-3
#: a scan grid point below a warm root is safe without an evaluation where a lower bound of its margin (the last
#: tick's, carried over the wind's turn) exceeds this (the margins are O(0.1-1) per unit weight; rounding ~1e-15)
FLOOR_SLACK = 1e-9


def critical_wind_speed(batch: VehicleBatch, relative_angle_deg, vehicle_speed_kmh, friction, camber, *,
                        cap_mps: float = 80.0, eta_limit: float = 1.0) -> np.ndarray:
    """Critical mean wind speed U (m/s) per mode, shape broadcast(inputs) + (n_mode,), `modes.table()` order.

    Inputs broadcast as for `limit_states.margins` (leading class axis). +inf where not reached up to cap_mps,
    0 where unsafe already in still air (e.g. friction below rolling resistance, or steep camber), NaN where an
    input is NaN (never a reassuring +inf for bad data). Solved per limit state of COMPONENTS
    (`component_critical_speeds`); a mode's is its lowest component's (`modes.combine_critical`).
    """
    roots = component_critical_speeds(batch, relative_angle_deg, vehicle_speed_kmh, friction, camber,
                                      cap_mps=cap_mps, eta_limit=eta_limit)[0]
    return modes.combine_critical(roots)


def component_critical_speeds(batch: VehicleBatch, relative_angle_deg, vehicle_speed_kmh, friction, camber, *,
                              cap_mps: float = 80.0, eta_limit: float = 1.0, start: np.ndarray | None = None,
                              floor: np.ndarray | None = None, turn_deg=None
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(critical U per component, shape broadcast(inputs) + (4,) in COMPONENTS order; True where it was solved
    warm; lower bounds of the margins at the scan grid, that shape + (SCAN_POINTS,), NaN = unknown; dU/d angle
    at each warm root, m/s per deg, from the slopes of its last Newton step (-(dg/d angle) / (dg/dU)), NaN
    where scanned: the next tick's start moves along it, `warm.solve_critical`), one row each
    in `component_margins_flat`. ``start``: the same shape, each row's last root (NaN = none): rows with a root in
    (0, cap) start Newton there, rows at 0 keep 0 if the margin is still <= 0 in still air, all others (and every
    warm row that fails, module docstring) take the scan. ``floor``: the last call's bounds, valid at angles
    ``turn_deg`` (broadcast(inputs)) away from this call's, all else equal: carried over the turn by
    `_margin_kernel.angle_slope_bound`, they spare the bracket check the grid points they prove safe."""
    shape, row, x = component_points(batch, (0.0, relative_angle_deg, friction, vehicle_speed_kmh, camber))
    tables = component_tables(batch, eta_limit)
    out, warm, turn_slope = np.full(row.size, np.nan), np.zeros(row.size, bool), np.full(row.size, np.nan)
    grid = np.linspace(0.0, cap_mps, SCAN_POINTS)
    known = None
    if start is not None:
        r0 = np.broadcast_to(np.asarray(start, dtype=float), shape + (len(COMPONENTS),)).reshape(-1)
        inner = np.flatnonzero((r0 > 0.0) & (r0 < cap_mps))
        every = inner.size == row.size  # (a storm's usual tick) the arrays themselves, no gathers or scatter
        known = None if every else np.full((row.size, SCAN_POINTS), np.nan)
        if inner.size:
            last = None
            if floor is not None:
                turn = np.repeat(np.broadcast_to(np.asarray(turn_deg, dtype=float), shape).reshape(-1), len(COMPONENTS))
                last = (floor.reshape(-1, SCAN_POINTS), turn) if every else \
                    (floor.reshape(-1, SCAN_POINTS)[inner], turn[inner])
            if every:
                root, ok, known, slope = _newton_roots(tables, row, x, r0, grid, last)
            else:
                root, ok, known[inner], slope = _newton_roots(tables, row[inner], x[inner], r0[inner], grid, last)
            out[inner[ok]], warm[inner[ok]], turn_slope[inner[ok]] = root[ok], True, slope[ok]
        zero = np.flatnonzero(r0 == 0.0)
        if zero.size:
            known[zero, 0] = component_margins_flat(tables, row[zero], x[zero])  # x[:, 0] is U = 0
            still = known[zero, 0] <= 0.0
            out[zero[still]], warm[zero[still]] = 0.0, True
    cold = np.flatnonzero(~warm)
    if cold.size == row.size:  # no start (a cold solve): every row scanned, no scatter
        out, known = _scan_roots(tables, row, x, grid)
    elif cold.size:
        out[cold], known[cold] = _scan_roots(tables, row[cold], x[cold], grid)
    n_comp = len(COMPONENTS)
    return (out.reshape(shape + (n_comp,)), warm.reshape(shape + (n_comp,)),
            known.reshape(shape + (n_comp, SCAN_POINTS)), turn_slope.reshape(shape + (n_comp,)))


def _newton_roots(tables, row: np.ndarray, x: np.ndarray, r0: np.ndarray, grid: np.ndarray, last=None):
    """(root, ok, known, dU/d angle) per row from Newton steps in U from r0 on the analytic slope, safeguarded
    (module docstring); ok only where the steps converged (NEWTON_STOP_MPS) inside (0, cap) and the root passes
    the bracket check; dU/d angle (per deg) from the slopes at the last step's start. ``last``: (floor (n,
    SCAN_POINTS), turn (n,)), lower bounds of the margins at the scan grid valid at an angle ``turn`` deg from
    this one (NaN = none): a grid point below the root whose bound, carried over the turn
    (`angle_slope_bound`), exceeds FLOOR_SLACK is safe without an evaluation. known (n, SCAN_POINTS): the bounds
    at this angle (evaluated below the root where not proven, carried elsewhere; NaN without ``last``)."""
    n, cap_mps = row.size, grid[-1]
    u, done, left = r0.copy(), np.zeros(n, bool), np.arange(n)  # left: the rows still stepping
    u_at, g_at, du_db = np.zeros(n), np.zeros(n), np.full(n, np.nan)  # the last step's start, the margin there
    cb, sb = angle_trig(x)  # each row's angle stays while U steps
    for _ in range(NEWTON_ITERATIONS):
        if left.size == n:  # every row still stepping: the arrays themselves, not gathered copies
            pts, rows, trig = x.copy(), row, (cb, sb)
            pts[:, 0] = u
        else:
            pts, rows, trig = x[left], row[left], (cb[left], sb[left])
            pts[:, 0] = u[left]
        g, slope, turn = component_margins_flat(tables, rows, pts, gradient="speed", trig=trig)
        with np.errstate(divide="ignore", invalid="ignore"):
            u_new = pts[:, 0] - g / slope
        ok = (slope < 0.0) & (u_new > 0.0) & (u_new < cap_mps)  # NaN fails every comparison: the row is dropped
        conv = ok & (np.abs(u_new - pts[:, 0]) <= NEWTON_STOP_MPS)
        u[left[ok]] = u_new[ok]
        done[left[conv]] = True
        u_at[left[conv]], g_at[left[conv]], du_db[left[conv]] = pts[conv, 0], g[conv], -turn[conv] / slope[conv]
        left = left[ok & ~conv]
        if not left.size:
            break
    # the bracket check, one call: the last step's start u_at lies within NEWTON_STOP_MPS of U, on the safe side
    # (g > 0, below U) or not; the other end is U + d or U - d, and every scan grid point below the lower end not
    # proven safe is evaluated
    up = g_at > 0.0
    other = np.where(up, u + WARM_BRACKET_MPS, u - WARM_BRACKET_MPS)
    lower_end = np.where(done, np.where(up, u_at, other), -np.inf)
    # the grid points below a lower end are a prefix of each row: the mask and its indices over the columns of the
    # longest prefix only (the same points, in the same order)
    span = int(np.searchsorted(grid, np.max(lower_end, initial=-np.inf)))
    below = grid[:span] < lower_end[:, None]  # (n, span)
    if last is None:
        known = np.full((n, grid.size), np.nan)
    else:  # every grid point's bound carried over the turn (those above the root too: still bounds)
        c0, c1 = angle_slope_bound(tables, row, x)
        known = (c0 * last[1])[:, None] * grid  # (n, SCAN_POINTS), in place: the same bounds, fewer temporaries
        known += (c1 * last[1])[:, None] * (grid * grid)
        np.subtract(last[0], known, out=known)
    with np.errstate(invalid="ignore"):
        owner, gi = np.nonzero(below & ~(known[:, :span] > FLOOR_SLACK))
    pts = np.concatenate([x, x[owner]])  # every row at its other end, then the grid points to evaluate
    pts[:, 0] = np.concatenate([other, grid[gi]])
    g = component_margins_flat(tables, np.concatenate([row, row[owner]]), pts,
                               trig=(np.concatenate([cb, cb[owner]]), np.concatenate([sb, sb[owner]])))
    known[owner, gi] = g[n:]
    unsafe_below = np.bincount(owner[~(g[n:] > 0.0)], minlength=n) > 0
    ok = done & np.where(up, g[:n] <= 0.0, g[:n] > 0.0) & ~unsafe_below
    return u, ok, known, du_db


def _scan_roots(tables, row: np.ndarray, x: np.ndarray, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(critical U, margins at the scan grid (n, SCAN_POINTS)) per row by the cold solve: the scan on ``grid``
    (SCAN_POINTS points 0..cap), then Illinois in the first bracket (module docstring); 0 unsafe in still air,
    +inf not reached, NaN where a margin is NaN."""

    def g(u, rows=row, base=x):  # margins of every (point, component) row at its own U
        pts = base.copy()
        pts[:, 0] = u
        return component_margins_flat(tables, rows, pts)

    n = row.size
    big = np.repeat(x, SCAN_POINTS, axis=0)
    big[:, 0] = np.tile(grid, n)
    scan = component_margins_flat(tables, np.repeat(row, SCAN_POINTS), big).reshape(n, SCAN_POINTS)
    unsafe = scan <= 0.0
    first = np.argmax(unsafe, axis=-1)
    reached = np.any(unsafe, axis=-1)
    at_zero = unsafe[:, 0]
    hi_idx = np.maximum(first, 1)
    lo_u, hi_u = grid[hi_idx - 1], grid[hi_idx]
    ar = np.arange(n)
    g_lo, g_hi = scan[ar, hi_idx - 1], scan[ar, hi_idx]
    active = reached & ~at_zero
    side = np.zeros(n, dtype=np.int8)                                # Illinois: which end was kept last time
    est = 0.5 * (lo_u + hi_u)
    for _ in range(ILLINOIS_ITERATIONS):
        denom = g_lo - g_hi
        safe_denom = np.where(denom != 0.0, denom, 1.0)
        u_new = np.where(denom != 0.0, lo_u + (hi_u - lo_u) * g_lo / safe_denom, 0.5 * (lo_u + hi_u))
        u_new = np.clip(u_new, lo_u, hi_u)
        g_new = g(u_new)
        to_hi = g_new <= 0.0                                          # root in [lo, new]
        # Illinois: halve the retained end's value when the same end is kept twice in a row.
        g_lo_next = np.where(to_hi, np.where(side == -1, 0.5 * g_lo, g_lo), g_new)
        g_hi_next = np.where(to_hi, g_new, np.where(side == 1, 0.5 * g_hi, g_hi))
        lo_u, hi_u = np.where(to_hi, lo_u, u_new), np.where(to_hi, u_new, hi_u)
        side = np.where(to_hi, -1, 1).astype(np.int8)
        g_lo, g_hi = g_lo_next, g_hi_next
        step, est = np.abs(u_new - est), u_new
        if np.all(~active | (step <= TOLERANCE_MPS) | (hi_u - lo_u <= TOLERANCE_MPS)):
            break
    out = np.where(at_zero, 0.0, np.where(reached, est, np.inf))
    return np.where(np.isnan(scan).any(axis=-1), np.nan, out), scan


#: the gust check's direction spread: critical wind speeds at the mean relative angle and 1 and 2 direction sds
#: either side (two sds hold 95 % of a normal direction distribution)
GUST_ANGLE_OFFSETS_SD = (-2.0, -1.0, 0.0, 1.0, 2.0)


def _column(x) -> np.ndarray:
    """x with a trailing axis of one (a scalar as shape (1, 1)), to broadcast against the angle offsets."""
    x = np.asarray(x, dtype=float)
    return (x.reshape(1) if x.ndim == 0 else x)[..., None]


def gust_angles(relative_angle_deg, relative_angle_sd_deg) -> np.ndarray:
    """The gust check's relative angles, deg: shape broadcast(inputs) + (len(GUST_ANGLE_OFFSETS_SD),)."""
    return _column(relative_angle_deg) + np.asarray(GUST_ANGLE_OFFSETS_SD) * _column(relative_angle_sd_deg)


def gust_component_critical_speeds(batch: VehicleBatch, relative_angle_deg, relative_angle_sd_deg,
                                   vehicle_speed_kmh, friction, camber, *, cap_mps: float = 80.0,
                                   eta_limit: float = 1.0, start: np.ndarray | None = None,
                                   floor: np.ndarray | None = None, turn_deg=None
                                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`component_critical_speeds` at every angle of `gust_angles`: (roots, warm, margin bounds, dU/d angle),
    shape broadcast(inputs) + (n_offset, 4) (+ (SCAN_POINTS,) for the bounds); ``start`` the same shape (the last
    tick's roots, NaN = none), ``floor`` and ``turn_deg`` (broadcast(inputs) + (n_offset,)) as there, one call
    over all angles."""
    return component_critical_speeds(batch, gust_angles(relative_angle_deg, relative_angle_sd_deg),
                                     _column(vehicle_speed_kmh), _column(friction), _column(camber),
                                     cap_mps=cap_mps, eta_limit=eta_limit, start=start, floor=floor,
                                     turn_deg=turn_deg)


def gust_combine(roots: np.ndarray) -> np.ndarray:
    """Critical wind speed per mode from `gust_component_critical_speeds`' roots (..., n_offset, 4): the lowest
    over the offsets of each mode's lowest component, shape (..., n_mode)."""
    return last_axis(np.minimum, np.moveaxis(modes.combine_critical(roots), -2, -1))


def gust_critical_wind_speed(batch: VehicleBatch, relative_angle_deg, relative_angle_sd_deg, vehicle_speed_kmh,
                             friction, camber, *, cap_mps: float = 80.0, eta_limit: float = 1.0) -> np.ndarray:
    """The critical wind speed the gust check uses: the lowest of `critical_wind_speed` over the mean relative angle
    and up to two direction sds either side of it (GUST_ANGLE_OFFSETS_SD), m/s, shape as `critical_wind_speed`.

    A 3-s gust does not blow from the 10-min mean direction: its direction varies as the mean's does (Snæbjörnsson
    et al. 2007, Table 2: sd 7.5 deg), so a gust checked at the mean angle alone would pass where a gust a few
    degrees nearer the beam tips or slides the vehicle (tail-quartering winds most: the limit falls steeply there).
    Inputs broadcast as for `critical_wind_speed` (leading class axis); one root-finding call over all angles.
    """
    roots = gust_component_critical_speeds(batch, relative_angle_deg, relative_angle_sd_deg, vehicle_speed_kmh,
                                           friction, camber, cap_mps=cap_mps, eta_limit=eta_limit)[0]
    return gust_combine(roots)
