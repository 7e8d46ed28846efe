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


period = compiled(_period)
rebase = compiled(_rebase)
