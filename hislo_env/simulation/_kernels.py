"""Compiled (numba) forms of the fast tier's per-env linear algebra, each with its numpy
reference in `hislo_env.simulation.fast` (tests/test_fast_tier.py checks that they agree).

The envs of a batch sit in different bases of the linear truck (one per grid payload), so
in array form the control period and the rebase are a few matrix products per basis
present: for a few envs per basis, call overhead, not arithmetic. Compiled, one call goes
through the envs with each env's own tables (the same sums, in another order: the results
differ by rounding). ``cache=True`` keeps the machine code on disk (``__pycache__``).
Without numba, `fast` uses the numpy forms.
"""

from __future__ import annotations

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


period = compiled(_period)
bed_forces = compiled(_bed_forces)
land = compiled(_land)
rebase = compiled(_rebase)
