"""Compiled (numba) forms of the fast tier's per-env linear algebra, each with its numpy
reference in `hislo_env.simulation.fast` (tests/test_fast_tier.py checks that they agree).

The envs of a batch sit in different bases of the linear truck (one per grid payload), so
in array form the control period and the rebase are a few matrix products per basis
present: for a few envs per basis, call overhead, not arithmetic. Compiled, one call goes
through the envs with each env's own tables (the same sums, in another order: the results
differ by rounding). The material's steps of a control period (the dipper's plan, the
lumps' launch, their landing, the contact pulses and bed forces, the landed lumps' ledger)
are in array form some tens of numpy calls on a few lumps each: compiled, one call each.
`_plan`, `_launch` (but for an ulp of its power), `_start_pulses` and `_settle` give the
numpy forms' floats; the others (and `_outputs`, a control period's read-outs) agree to
rounding (tests/test_fast_tier.py says to what).
Four kernels are the full env's, each giving its numpy form's results: `_slump`, the
pile's slumping (`Pile._slumped`, tests/test_units.py); `_ceiling`, how high the columns
may rise under the moving lumps (`Pile._ceiling`, tests/test_units.py); `_column_indices`,
the columns under points (`Pile.heights_at`); and `_first_clear`, the door's test for a
free place (`LoadingSim._first_clear`); whole episodes with and without them in
tests/test_compiled_full_env.py. ``cache=True`` keeps the machine code on disk
(``__pycache__``). Without numba, `fast`, `Pile` and `LoadingSim` use the numpy forms.
"""

from __future__ import annotations

import math

import numpy as np

from hislo_env.iso2631._kernels import compiled

_G_END = 1.0 + np.exp(-2.0)  # `fast._G_END`: integral of (2 - u) exp(-u) over [0, 2]


def _period(z0, w, keys, G, rows, partner, imag, n_rows, T, E, lam_l, Y, z_end):  # pragma: no cover
    """`FastLoadingSim._period` of every env at once, in place: env e (modal state z0[e],
    inputs w[e] (S*3)) with the block tables of basis keys[e] (T (K, 3L, L*n_out), E (K, 3L,
    2n), lam_l (K, n)): its outputs into Y[e] (S*n_out), its final state into z_end[e].

    The free response Re(sum_i z_i G_i) is summed over conjugate pairs: with G_i' = conj(G_i)
    for the partner i' of mode i, Re(z_i G_i + z_i' G_i') = Re((z_i + conj(z_i')) G_i), so
    each pair is two real rows of G (Re G_i, -Im G_i) and each real mode one (``n_rows[k]``
    rows of G (K, R, L*n_out)); row r takes the real (``imag[k, r]`` False) or imaginary part
    of z[rows[k, r]] + conj(z[partner[k, r]]) (``partner`` -1: the mode alone)."""
    m, n = z0.shape
    n3 = T.shape[1]
    ny = G.shape[2]
    blocks = w.shape[1] // n3
    free = np.empty(ny)
    forced = np.empty(ny)
    push = np.empty(2 * n)
    z = np.empty(n, dtype=np.complex128)
    for e in range(m):
        k = keys[e]
        Gk, Tk, Ek, lk = G[k], T[k], E[k], lam_l[k]
        z[:] = z0[e]
        for b in range(blocks):
            wb = w[e, b * n3 : (b + 1) * n3]
            # outputs of the block: Re(sum_i z_i G_i) + wb T
            free[:] = 0.0
            for r in range(n_rows[k]):
                i, p = rows[k, r], partner[k, r]
                if imag[k, r]:
                    a = z[i].imag - z[p].imag if p >= 0 else z[i].imag
                else:
                    a = z[i].real + z[p].real if p >= 0 else z[i].real
                g = Gk[r]
                for j in range(ny):
                    free[j] += a * g[j]
            forced[:] = 0.0
            push[:] = 0.0
            for q in range(n3):
                a = wb[q]
                tq, eq = Tk[q], Ek[q]
                for j in range(ny):
                    forced[j] += a * tq[j]
                for j in range(2 * n):
                    push[j] += a * eq[j]
            yb = Y[e, b * ny : (b + 1) * ny]
            for j in range(ny):
                yb[j] = free[j] + forced[j]
            for i in range(n):
                z[i] = z[i] * lk[i] + complex(push[2 * i], push[2 * i + 1])
        z_end[e] = z


def _rebase(z, rows, old_keys, new_keys, dq, VT_re, VT_im, VinvT_re, VinvT_im, VinvT_q):  # pragma: no cover
    """`FastLoadingSim._rebase`'s change of modal state, in place on z[rows[e]]: in the same
    basis, z - V^-1 (dq, 0); else V_new^-1 (Re(V_old z) - (dq, 0)). The matrices come
    transposed, real and imaginary parts apart (V^T of each basis: VT_re + i VT_im), so that
    the products run along contiguous rows."""
    n = z.shape[1]
    nv = dq.shape[1]
    x = np.empty(n)
    zr = np.empty(n)
    zi = np.empty(n)
    for e in range(rows.size):
        r = rows[e]
        ko, kn = old_keys[e], new_keys[e]
        if ko == kn:
            for j in range(n):
                acc = 0.0j
                for i in range(nv):
                    acc += dq[e, i] * VinvT_q[kn, i, j]
                z[r, j] -= acc
            continue
        # x = Re(V z) - (dq, 0)
        x[:] = 0.0
        ar, ai = VT_re[ko], VT_im[ko]
        for j in range(n):
            cr, ci = z[r, j].real, z[r, j].imag
            rr, ri = ar[j], ai[j]
            for i in range(n):
                x[i] += rr[i] * cr - ri[i] * ci
        for i in range(nv):
            x[i] -= dq[e, i]
        # z = V^-1 x
        zr[:] = 0.0
        zi[:] = 0.0
        br, bi = VinvT_re[kn], VinvT_im[kn]
        for j in range(n):
            xj = x[j]
            rr, ri = br[j], bi[j]
            for i in range(n):
                zr[i] += rr[i] * xj
                zi[i] += ri[i] * xj
        for i in range(n):
            z[r, i] = complex(zr[i], zi[i])


def _bed_forces(
    idx, t0, dt, n, p_on, p_t, p_j, p_tau, p_x, p_y, wp, l_rows, l_t, l_m, l_x, l_y, g, fm
):  # pragma: no cover - compiled
    """`FastLoadingSim._bed_forces_numpy` in one pass, into ``fm`` (m, n, 4) (zeros on entry):
    the contact pulses of envs ``idx`` (rows of p_*, slots in order; ended ones switched off in
    ``p_on``), then the lumps come to rest (env rows ``l_rows`` of ``idx``, landing times ``l_t``,
    masses, places), each term added to its env's sums in the same order as `_sum_rows`."""
    m = idx.size
    Q = p_on.shape[1]
    ge = _G_END
    for e in range(m):
        k = idx[e]
        wx, wy = wp[e, 0], wp[e, 1]
        for q in range(Q):
            if not p_on[k, q]:
                continue
            tl, jj, tau = p_t[k, q], p_j[k, q], p_tau[k, q]
            rx, ry = p_x[k, q] - wx, p_y[k, q] - wy
            for s in range(n):
                ts = t0[e] + dt * s
                u0 = (ts - tl) / tau
                # `fast._pulse_integral` at the substep's end and start
                u1 = min(max(u0 + dt / tau, 0.0), 2.0)
                ua = min(max(u0, 0.0), 2.0)
                mean = jj * (((u1 - 1.0) * np.exp(-u1) + 1.0) - ((ua - 1.0) * np.exp(-ua) + 1.0))
                mean /= ge * dt
                if u0 >= 0.0 and u0 < 2.0:
                    sampled = jj * (2.0 - u0) * np.exp(-u0) / (ge * tau)
                else:
                    sampled = 0.0
                fm[e, s, 0] += mean
                fm[e, s, 1] += -ry * mean
                fm[e, s, 2] += rx * mean
                fm[e, s, 3] += sampled
            if t0[e] + dt * (n - 1) + dt >= tl + 2.0 * tau:
                p_on[k, q] = False
    for i in range(l_rows.size):
        e = l_rows[i]
        tl = l_t[i]
        weight = l_m[i] * g
        rx, ry = l_x[i] - wp[e, 0], l_y[i] - wp[e, 1]
        for s in range(n):
            tr = t0[e] + dt * s
            frac = min(max((tr + dt - tl) / dt, 0.0), 1.0)
            force = weight * frac
            fm[e, s, 0] += force
            fm[e, s, 1] += -ry * force
            fm[e, s, 2] += rx * force
            fm[e, s, 3] += weight if tr >= tl else 0.0


def _bed_wrench(
    idx,
    t0,
    dt,
    n,
    p_on,
    p_t,
    p_j,
    p_tau,
    p_dir,
    p_x,
    p_y,
    p_z,
    p_box,
    wp,
    l_rows,
    l_t,
    l_m,
    l_x,
    l_y,
    floor_z,
    g,
    fm,
):  # pragma: no cover - compiled
    """`FastLoadingSim._bed_wrench_numpy` in one pass, into ``fm`` (m, n, 7) (zeros on entry):
    the pulses of envs ``idx`` (contact pulses and the rolls' constant forces, along their
    directions, at their points; ended ones switched off in ``p_on``), then the lumps come
    to rest, each term's wrench about its env's point added in the order of `_sum_rows`.
    ``floor_z`` (m,): the body floor's height of each env where ``wp`` is; ``p_z`` is above it."""
    m = idx.size
    Q = p_on.shape[1]
    ge = _G_END
    for e in range(m):
        k = idx[e]
        wx, wy, wz = wp[e, 0], wp[e, 1], wp[e, 2] - floor_z[e]
        for q in range(Q):
            if not p_on[k, q]:
                continue
            tl, jj, tau = p_t[k, q], p_j[k, q], p_tau[k, q]
            ux, uy, uz = p_dir[k, q, 0], p_dir[k, q, 1], p_dir[k, q, 2]
            rx, ry, rz = p_x[k, q] - wx, p_y[k, q] - wy, p_z[k, q] - wz
            box = p_box[k, q]
            end = tl + (tau if box else 2.0 * tau)
            # the substeps the pulse reaches (outside them its mean and reading are exactly 0)
            s0 = min(max(int((tl - t0[e]) / dt) - 1, 0), n)
            s1 = min(max(int((end - t0[e]) / dt) + 2, 0), n)
            for s in range(s0, s1):
                ts = t0[e] + dt * s
                if box:
                    overlap = min(ts + dt, tl + tau) - max(ts, tl)
                    mean = jj * max(overlap, 0.0) / (tau * dt)
                    sampled = jj / tau if (ts >= tl and ts < tl + tau) else 0.0
                else:
                    u0 = (ts - tl) / tau
                    u1 = min(max(u0 + dt / tau, 0.0), 2.0)
                    ua = min(max(u0, 0.0), 2.0)
                    mean = jj * (((u1 - 1.0) * np.exp(-u1) + 1.0) - ((ua - 1.0) * np.exp(-ua) + 1.0))
                    mean /= ge * dt
                    if u0 >= 0.0 and u0 < 2.0:
                        sampled = jj * (2.0 - u0) * np.exp(-u0) / (ge * tau)
                    else:
                        sampled = 0.0
                fx, fy, fz = mean * ux, mean * uy, mean * uz
                fm[e, s, 0] += fx
                fm[e, s, 1] += fy
                fm[e, s, 2] += fz
                fm[e, s, 3] += ry * fz - rz * fy
                fm[e, s, 4] += rz * fx - rx * fz
                fm[e, s, 5] += rx * fy - ry * fx
                fm[e, s, 6] += sampled * -uz
            if t0[e] + dt * (n - 1) + dt >= end:
                p_on[k, q] = False
    for i in range(l_rows.size):
        e = l_rows[i]
        tl = l_t[i]
        weight = l_m[i] * g
        rx, ry = l_x[i] - wp[e, 0], l_y[i] - wp[e, 1]
        for s in range(n):
            tr = t0[e] + dt * s
            frac = min(max((tr + dt - tl) / dt, 0.0), 1.0)
            fz = -weight * frac
            fm[e, s, 2] += fz
            fm[e, s, 3] += ry * fz
            fm[e, s, 4] += -rx * fz
            fm[e, s, 6] += weight if tr >= tl else 0.0


def _slope_pulses(
    env,
    t_land,
    v,
    h,
    mass,
    x,
    y,
    spill,
    centre,
    restitution,
    kappa,
    slope,
    contact_height,
    tau_material,
    tau_steel,
    x_lo,
    x_hi,
    half_y,
    roll_accel,
    p_head,
    p_on,
    p_t,
    p_j,
    p_tau,
    p_dir,
    p_x,
    p_y,
    p_z,
    p_box,
    xe,
    ye,
):  # pragma: no cover - compiled
    """`FastLoadingSim._slope_pulses`'s pulses (after the flight slots are cleared), lump by
    lump in env order: each lump's landing, roll and stop go to its env's next pulse slots,
    and where it stops into ``xe``, ``ye``. Returns False if an env's pulse slots are full."""
    Q = p_on.shape[1]
    e_, a = restitution, roll_accel
    cos = 1.0 / math.sqrt(1.0 + slope * slope)
    sin = slope * cos
    order = np.argsort(env, kind="mergesort")
    for o in range(order.size):
        i = order[o]
        k = env[i]
        xe[i], ye[i] = x[i], y[i]
        dx, dy = x[i] - centre[k, 0], y[i] - centre[k, 1]
        rho = math.hypot(dx, dy)
        on_mat = h[i] >= contact_height
        on_slope = on_mat and rho > 1e-6
        hx = dx / rho if on_slope else 0.0
        hy = dy / rho if on_slope else 0.0
        mv = mass[i] * v[i]
        z_land = h[i]  # (above the body's floor)
        if on_slope:
            jh = -(e_ + kappa) * sin * cos * mv
            jz = -(1.0 + e_ * cos * cos - kappa * sin * sin) * mv
        else:
            jh = 0.0
            jz = -(1.0 + e_) * mv
        tau = tau_material if on_mat else tau_steel
        # (the pulses as `_push_pulses` stores them: magnitude and unit direction)
        jx, jy = jh * hx, jh * hy
        mag = math.sqrt(jx * jx + jy * jy + jz * jz)
        if mag > 0.0:
            q = p_head[k]
            if p_on[k, q]:
                return False
            p_on[k, q], p_t[k, q], p_j[k, q], p_tau[k, q] = True, t_land[i], mag, tau
            p_dir[k, q, 0], p_dir[k, q, 1], p_dir[k, q, 2] = jx / mag, jy / mag, jz / mag
            p_x[k, q], p_y[k, q], p_z[k, q], p_box[k, q] = x[i], y[i], z_land, False
            p_head[k] = (q + 1) % Q
        if not on_slope or spill[i]:
            continue
        u0 = kappa * v[i] * sin
        tx, ty = np.inf, np.inf
        if hx > 0.0:
            tx = (x_hi - x[i]) / hx
        elif hx < 0.0:
            tx = (x_lo - x[i]) / hx
        if hy > 0.0:
            ty = (half_y - y[i]) / hy
        elif hy < 0.0:
            ty = (-half_y - y[i]) / hy
        length = min(h[i] / sin, max(min(tx, ty), 0.0) / cos)
        if a > 0.0:
            travel = length
            u1 = math.sqrt(u0 * u0 + 2.0 * a * length)
            dur = (u1 - u0) / a
        elif a < 0.0:
            stop = u0 * u0 / (-2.0 * a)
            travel = min(stop, length)
            u1 = math.sqrt(max(u0 * u0 + 2.0 * a * travel, 0.0))
            if stop <= length:
                u1 = 0.0
            dur = (u0 - u1) / -a
        else:
            travel, u1 = length, u0
            dur = length / u0 if u0 > 0.0 else 0.0
        # (kappa = 0 and a <= 0: the lump stays where it lands, no roll)
        if not (travel > 1e-6 and dur > 0.0 and math.isfinite(dur)):
            continue
        tgx, tgy, tgz = cos * hx, cos * hy, -sin
        if a != 0.0:
            f = -(mass[i] * a * dur)
            bx, by, bz = f * tgx, f * tgy, f * tgz
            mag = math.sqrt(bx * bx + by * by + bz * bz)
            if mag > 0.0:
                q = p_head[k]
                if p_on[k, q]:
                    return False
                p_on[k, q], p_t[k, q], p_j[k, q], p_tau[k, q] = True, t_land[i], mag, dur
                p_dir[k, q, 0], p_dir[k, q, 1], p_dir[k, q, 2] = bx / mag, by / mag, bz / mag
                half = 0.5 * travel
                p_x[k, q], p_y[k, q], p_z[k, q] = x[i] + half * tgx, y[i] + half * tgy, z_land + half * tgz
                p_box[k, q] = True
                p_head[k] = (q + 1) % Q
        ex, ey, ez = x[i] + travel * tgx, y[i] + travel * tgy, z_land + travel * tgz
        if u1 > 0.0:
            mag = mass[i] * u1  # along the tangent, a unit vector
            q = p_head[k]
            if p_on[k, q]:
                return False
            p_on[k, q], p_t[k, q], p_j[k, q], p_tau[k, q] = True, t_land[i] + dur, mag, tau_material
            p_dir[k, q, 0], p_dir[k, q, 1], p_dir[k, q, 2] = tgx, tgy, tgz
            p_x[k, q], p_y[k, q], p_z[k, q], p_box[k, q] = ex, ey, ez, False
            p_head[k] = (q + 1) % Q
        xe[i], ye[i] = ex, ey
    return True


def _land(
    idx, t0, t1, f_on, f_x, f_y, f_z0, f_vz0, f_t0, f_r, apex, centre, slope, floor_z, g
):  # pragma: no cover - compiled
    """`FastLoadingSim._land_numpy` in one pass: the lumps in flight in envs ``idx`` (control
    period [t0, t1) of each, heap apex and centre) that reach the material under them in it:
    (env rows, slots, landing times, impact speeds, heap heights under them), env by env and
    slot by slot (the order of np.nonzero)."""
    m, F = idx.size, f_on.shape[1]
    count = 0
    for e in range(m):
        for q in range(F):
            if f_on[idx[e], q]:
                count += 1
    rows = np.empty(count, dtype=np.int64)
    slots = np.empty(count, dtype=np.int64)
    t_land = np.empty(count)
    v = np.empty(count)
    h = np.empty(count)
    hits = 0
    for e in range(m):
        k = idx[e]
        for q in range(F):
            if not f_on[k, q]:
                continue
            rho = np.hypot(f_x[k, q] - centre[e, 0], f_y[k, q] - centre[e, 1])
            hq = max(apex[e] - slope * rho, 0.0)
            zc = floor_z + hq + f_r[k, q]
            z0, vz0, tl0 = f_z0[k, q], f_vz0[k, q], f_t0[k, q]
            drop = max(z0 - zc, 0.0)
            tau = (vz0 + np.sqrt(vz0 * vz0 + 2.0 * g * drop)) / g
            tl = max(tl0 + tau, t0[e])
            if tl < t1[e]:
                rows[hits], slots[hits], t_land[hits] = e, q, tl
                v[hits] = abs(vz0 - g * max(tl - tl0, 0.0))
                h[hits] = hq
                hits += 1
    return rows[:hits], slots[:hits], t_land[:hits], v[:hits], h[:hits]


def _plan(
    idx,
    rate_cmd,
    height_cmd,
    floor_limit,
    rate_now,
    height_now,
    door_kg,
    slew_step,
    hoist_step,
    pass_mass,
    min_h,
    max_h,
    dt,
    rate,
    starts,
    speed,
):  # pragma: no cover - compiled
    """`FastLoadingSim._plan_numpy` env by env, into ``rate``, ``starts`` and ``speed`` (m, n):
    the door's rate slewed towards the command and cut at the pass's mass, the dipper's
    height moved towards its target at the hoist speed; ``rate_now`` and ``height_now``
    advanced to the period's end. The same operations in the same order (cumulated sums
    sequential, as numpy's cumsum)."""
    m, n = rate.shape
    for e in range(m):
        k = idx[e]
        r0 = rate_now[k]
        room = max(pass_mass - door_kg[k], 0.0)
        cum = 0.0
        for j in range(n):
            lim = slew_step * (j + 1)
            r = r0 + min(max(rate_cmd[e] - r0, -lim), lim)
            cum += r
            c = cum * dt
            rate[e, j] = r if c <= room else max(0.0, room - (c - r * dt)) / dt
        target = min(max(max(height_cmd[e], floor_limit[e]), min_h), max_h)
        h0 = height_now[k]
        prev = h0
        for j in range(n):
            lim = hoist_step * (j + 1)
            end = h0 + min(max(target - h0, -lim), lim)
            starts[e, j] = prev
            speed[e, j] = (end - prev) / dt
            prev = end
        rate_now[k] = rate[e, n - 1]
        height_now[k] = prev


def _launch(
    idx,
    rate,
    height,
    speed,
    time_s,
    door_kg,
    next_lump,
    lump_cum,
    lump_m,
    lump_r,
    lump_off,
    lump_u,
    last_launch_s,
    spot,
    bulk_density,
    throughput,
    max_rate,
    door_area,
    floor_z,
    gap,
    dt,
    pass_mass,
    dipper_kg,
    f_head,
    f_on,
    f_m,
    f_r,
    f_x,
    f_y,
    f_z0,
    f_vz0,
    f_t0,
    f_u,
    placement,
    door_key,
    door_attempts,
    door_half,
    g,
    candidates,
    retry_steps,
):  # pragma: no cover - compiled
    """`FastLoadingSim._launch_numpy` env by env, in place: the lumps whose mass the door
    lets through this control period (``rate`` (m, n) from `_plan`) leave it in order, each
    at the first substep with enough mass through the door and no earlier than the previous
    lump's departure plus its own clearing time; they go into the flight slots. Returns
    False if an env has no free flight slot (the caller raises).

    With ``placement`` (``door_model: placement``; `FastLoadingSim._launch_placement_numpy`,
    the full env's door, `LoadingSim._events` and `_launch`), a due lump instead takes the
    first of ``candidates`` random places in the opening whose centre, at the door height
    less its radius and the gap, is clear of every lump in flight by ``gap``; with none, it
    tries again ``retry_steps`` substeps later (from substep 0 in the next control period).
    ``throughput``, ``last_launch_s`` and ``lump_off`` are then not used."""
    m, n = rate.shape
    K = lump_cum.shape[1]
    F = f_on.shape[1]
    W = 64  # at most this many lumps leave one env's door in a control step (as `_launch_numpy`)
    before = np.empty(n)
    u2 = np.empty(2)  # placement: a candidate place's two draws
    for e in range(m):
        k = idx[e]
        # the mass through the door before each substep
        d0 = door_kg[k]
        before[0] = d0
        acc = 0.0
        for j in range(n - 1):
            acc += rate[e, j]
            before[j + 1] = d0 + acc * dt
        # rate.sum() as numpy sums a row of at most 128 (pairwise: eight running sums, then
        # the rest), so that the door's mass is the same float as in `_launch_numpy`
        if n < 8:
            total = 0.0
            for j in range(n):
                total += rate[e, j]
        else:
            r8 = rate[e, :8].copy()
            j = 8
            while j < n - n % 8:
                for q in range(8):
                    r8[q] += rate[e, j + q]
                j += 8
            total = ((r8[0] + r8[1]) + (r8[2] + r8[3])) + ((r8[4] + r8[5]) + (r8[6] + r8[7]))
            while j < n:
                total += rate[e, j]
                j += 1
        door_kg[k] = d0 + total * dt
        top = before[0]
        for j in range(1, n):
            top = max(top, before[j])
        nl = next_lump[k]
        t0 = time_s[k]
        s_acc = 0.0
        best = -np.inf  # running max of release - S
        t_last = last_launch_s[k]
        s_from = 0  # placement: the substep of the last launch (the next one's earliest)
        count = 0
        for j in range(W):
            col = min(nl + j, K - 1)
            cum = lump_cum[k, col] * (1 - 1e-12)
            if not (top >= cum and col >= nl):
                break
            sub = 0  # the first substep with enough mass through the door
            for q in range(n):
                if before[q] < cum:
                    sub += 1
            mk, rk = lump_m[k, col], lump_r[k, col]
            if placement:
                s = max(sub, s_from)
                hx = max(door_half[0] - rk, 0.0)
                hy = max(door_half[1] - rk, 0.0)
                found = False
                cx = 0.0
                cy = 0.0
                while s < n:
                    t = t0 + s * dt
                    cz = floor_z + height[e, s] - rk - gap
                    base = door_attempts[k] * 2 * candidates
                    door_attempts[k] += 1
                    for c in range(candidates):
                        for a in range(2):  # splitmix64: draw base + 2c + a of the pass's stream
                            zz = door_key[k] + np.uint64(base + 2 * c + a) * _GOLDEN
                            zz = (zz ^ (zz >> np.uint64(30))) * _MIX1
                            zz = (zz ^ (zz >> np.uint64(27))) * _MIX2
                            zz = zz ^ (zz >> np.uint64(31))
                            u2[a] = float(zz >> np.uint64(11)) * (2.0 / 9007199254740992.0) - 1.0
                        cx = spot[k, 0] + hx * u2[0]
                        cy = spot[k, 1] + hy * u2[1]
                        clear = True
                        for f in range(F):
                            if not f_on[k, f]:
                                continue
                            tau = t - f_t0[k, f]
                            fz = f_z0[k, f] + f_vz0[k, f] * tau - 0.5 * g * tau * tau
                            dx, dy, dz = cx - f_x[k, f], cy - f_y[k, f], cz - fz
                            if math.sqrt(dx * dx + dy * dy + dz * dz) <= f_r[k, f] + rk + gap:
                                clear = False
                                break
                        if clear:
                            found = True
                            break
                    if found:
                        break
                    s += retry_steps
                if not found:
                    break
                s_from = s
            else:
                s_acc += mk / throughput
                release = t0 + sub * dt
                best = max(best, release - s_acc)
                t_k = s_acc + max(t_last, best)
                s = int(np.ceil((t_k - t0) / dt - 1e-9))
                if s >= n:
                    break
                cx = spot[k, 0] + lump_off[k, col, 0]
                cy = spot[k, 1] + lump_off[k, col, 1]
            slot = (f_head[k] + count) % F
            if f_on[k, slot]:
                return False
            if not placement:
                last_launch_s[k] = t_k
            r_launch = rate[e, s]
            phi = (r_launch / max_rate) ** 0.4
            exit_speed = r_launch / (bulk_density[k] * max(phi, 1e-12) * door_area) if phi > 0 else 0.0
            f_on[k, slot] = True
            f_m[k, slot], f_r[k, slot] = mk, rk
            f_x[k, slot] = cx
            f_y[k, slot] = cy
            f_z0[k, slot] = floor_z + height[e, s] - rk - gap
            f_vz0[k, slot] = speed[e, s] - exit_speed
            f_t0[k, slot] = time_s[k] + s * dt
            f_u[k, slot] = lump_u[k, col]
            dipper_kg[k] -= mk
            count += 1
        if count == 0:
            continue
        f_head[k] = (f_head[k] + count) % F
        next_lump[k] = nl + count
        dipper_kg[k] = max(dipper_kg[k], 0.0)
        if lump_cum[k, max(nl + count - 1, 0)] >= pass_mass:
            dipper_kg[k] = 0.0
    return True


# splitmix64 (Steele, Lea & Flood 2014): the n-th number of a stream is mix(key + n * GOLDEN),
# so an env's door draws are addressed by its attempt counter (no stored draws, the same
# numbers batched or alone). `fast.door_uniforms` is its numpy form; `_launch` has it inline
# (uniform in [-1, 1) from the top 53 bits).
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


def _start_pulses(
    idx,
    rows,
    slots,
    t_land,
    v,
    h,
    mass,
    x,
    y,
    restitution,
    contact_height,
    tau_material,
    tau_steel,
    f_on,
    p_head,
    p_on,
    p_t,
    p_j,
    p_tau,
    p_x,
    p_y,
):  # pragma: no cover - compiled
    """`FastLoadingSim._advance`'s new contact pulses, in place: the lumps landing this period
    (env rows ``rows`` of ``idx`` in ascending order, flight ``slots``) leave their flight
    slots and each starts a pulse in its env's next pulse slot, with the impulse
    (1 + e) m v and the time constant of what it lands on (material from
    ``contact_height`` (m) of heap up, else steel). Returns False if an env's pulse slots
    are full (the caller raises)."""
    Q = p_on.shape[1]
    for i in range(rows.size):
        k = idx[rows[i]]
        f_on[k, slots[i]] = False
        q = p_head[k]
        if p_on[k, q]:
            return False
        p_on[k, q] = True
        p_t[k, q] = t_land[i]
        p_j[k, q] = (1.0 + restitution) * mass[i] * v[i]
        p_tau[k, q] = tau_material if h[i] >= contact_height else tau_steel
        p_x[k, q], p_y[k, q] = x[i], y[i]
        p_head[k] = (q + 1) % Q
    return True


def _settle(
    idx,
    rows,
    mass,
    x,
    y,
    spill,
    bulk_density,
    centre_x,
    g,
    spilled_kg,
    body_kg,
    heap_m3,
    heap_moment,
    torque_fix,
):  # pragma: no cover - compiled
    """`FastLoadingSim._advance`'s ledger of the landed lumps (env rows ``rows`` of ``idx``),
    in place and in their order (as numpy's ``add.at``): a spilled one leaves the body, the
    others join the body's mass, the heap's volume and moment, and the moment correction of
    the payload's offset from the model heap's centre."""
    for i in range(rows.size):
        k = idx[rows[i]]
        m = mass[i]
        if spill[i]:
            spilled_kg[k] += m
            continue
        body_kg[k] += m
        heap_m3[k] += m / bulk_density[k]
        heap_moment[k, 0] += m * x[i]
        heap_moment[k, 1] += m * y[i]
        torque_fix[k, 0] += -(y[i] - 0.0) * m * g
        torque_fix[k, 1] += (x[i] - centre_x) * m * g


def _outputs(  # pragma: no cover - compiled
    idx, Y, f_sensor, c_seat, c_cab, c_w, c_stroke, stroke_static, last_w_rms, last_seat_rms,
    last_cab_rms, last_seat_acc, last_bed_n, last_peak_n, stroke_m, recent, recent_count,
):  # fmt: skip
    """`FastLoadingSim._outputs_numpy` in place: envs ``idx``'s control period of outputs
    ``Y`` (m, n, n_out; the seat stroke made absolute here) and sensed bed force
    ``f_sensor`` (m, n) into their per-step read-outs (r.m.s. over the period, last values,
    the largest force, the recent seat z mean squares). Plain sums over the period: they
    differ from numpy's pairwise means by rounding only."""
    m, n = f_sensor.shape
    w = recent.shape[1]
    for e in range(m):
        k = idx[e]
        s0 = stroke_static[k]
        for s in range(n):
            Y[e, s, c_stroke] += s0
        for a in range(3):
            sw = 0.0
            ss = 0.0
            for s in range(n):
                sw += Y[e, s, c_w[a]] * Y[e, s, c_w[a]]
                ss += Y[e, s, c_seat[a]] * Y[e, s, c_seat[a]]
            last_w_rms[k, a] = np.sqrt(sw / n)
            last_seat_rms[k, a] = np.sqrt(ss / n)
            last_seat_acc[k, a] = Y[e, n - 1, c_seat[a]]
        sc = 0.0
        peak = f_sensor[e, 0]
        for s in range(n):
            sc += Y[e, s, c_cab] * Y[e, s, c_cab]
            if f_sensor[e, s] > peak:
                peak = f_sensor[e, s]
        last_cab_rms[k] = np.sqrt(sc / n)
        last_bed_n[k] = f_sensor[e, n - 1]
        last_peak_n[k] = peak
        stroke_m[k] = Y[e, n - 1, c_stroke]
        for j in range(w - 1):
            recent[k, j] = recent[k, j + 1]
        recent[k, w - 1] = last_seat_rms[k, 2] ** 2
        recent_count[k] += 1


def _slump(h, limit_x, limit_y, iterations):  # pragma: no cover - compiled
    """`Pile._slumped_numpy` in place on ``h`` (nx, ny), the same floats: per iteration, each
    axis's neighbour pairs (i, i+1) with more than ``limit`` between them move a quarter of
    the excess from the higher to the lower, all pairs of the axis from the same heights
    (numpy's ``lo += flow; hi -= flow`` on views), x first, then y; until nothing moves."""
    nx, ny = h.shape
    fx = np.empty((max(nx - 1, 0), ny))
    fy = np.empty((nx, max(ny - 1, 0)))
    for _ in range(iterations):
        moved = False
        if nx > 1:
            top = -np.inf
            for i in range(nx - 1):
                for j in range(ny):
                    diff = h[i + 1, j] - h[i, j]
                    e = abs(diff) - limit_x
                    top = max(top, e)
                    fx[i, j] = np.copysign(0.25 * max(e, 0.0), diff)
            if top > 1e-9:
                moved = True
                for i in range(nx - 1):
                    for j in range(ny):
                        h[i, j] += fx[i, j]
                for i in range(nx - 1):
                    for j in range(ny):
                        h[i + 1, j] -= fx[i, j]
        if ny > 1:
            top = -np.inf
            for i in range(nx):
                for j in range(ny - 1):
                    diff = h[i, j + 1] - h[i, j]
                    e = abs(diff) - limit_y
                    top = max(top, e)
                    fy[i, j] = np.copysign(0.25 * max(e, 0.0), diff)
            if top > 1e-9:
                moved = True
                for i in range(nx):
                    for j in range(ny - 1):
                        h[i, j] += fy[i, j]
                for i in range(nx):
                    for j in range(ny - 1):
                        h[i, j + 1] -= fy[i, j]
        if not moved:
            break
    return h


def _first_clear(xy, z, pos, radii, radius, gap):  # pragma: no cover - compiled
    """`LoadingSim._first_clear_numpy` in one call, the same decisions from the same floats:
    the index of the first candidate centre (xy[c], z) farther than radii[j] + radius + gap
    from every lump j (pos: `LoadingSim._occupied`), or -1. Distances as numpy's norm sums
    the squares: (dx^2 + dy^2) + dz^2."""
    for c in range(xy.shape[0]):
        cx, cy = xy[c, 0], xy[c, 1]
        clear = True
        for j in range(pos.shape[0]):
            dx, dy, dz = cx - pos[j, 0], cy - pos[j, 1], z - pos[j, 2]
            if not math.sqrt(dx * dx + dy * dy + dz * dz) > radii[j] + radius + gap:
                clear = False
                break
        if clear:
            return c
    return -1


def _ceiling(ceiling, local_z, radii, i0, i1, j0, j1, floor_z, gap):  # pragma: no cover - compiled
    """`Pile._ceiling_numpy` in place on ``ceiling`` (nx, ny), the same floats: the columns
    [i0[k], i1[k]] x [j0[k], j1[k]] under lump k's square (`_column_indices` of its edges)
    kept at or below the height under the lump, max(z - r - floor_z - gap, 0) as Python's
    max gives it."""
    for k in range(local_z.shape[0]):
        below = local_z[k] - radii[k] - floor_z - gap
        height = 0.0 if 0.0 > below else below
        for i in range(i0[k], i1[k] + 1):
            for j in range(j0[k], j1[k] + 1):
                ceiling[i, j] = np.minimum(ceiling[i, j], height)
    return ceiling


def _column_indices(v, v0, dv, n):  # pragma: no cover - compiled
    """`Pile._column_x` (or `_column_y`) of every value in ``v``: Python's float floor
    division (which numba reproduces), clamped to [0, n - 1]."""
    out = np.empty(v.shape[0], dtype=np.int64)
    for k in range(v.shape[0]):
        out[k] = min(max(int((v[k] - v0) // dv), 0), n - 1)
    return out


period = compiled(_period)
bed_forces = compiled(_bed_forces)
bed_wrench = compiled(_bed_wrench)
slope_pulses = compiled(_slope_pulses)
land = compiled(_land)
rebase = compiled(_rebase)
plan = compiled(_plan)
launch = compiled(_launch)
start_pulses = compiled(_start_pulses)
settle = compiled(_settle)
slump = compiled(_slump)
outputs = compiled(_outputs)
first_clear = compiled(_first_clear)
ceiling = compiled(_ceiling)
column_indices = compiled(_column_indices)
