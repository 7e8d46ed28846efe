"""Compiled (numba) forms of sequential scans of `streaming`, each with its pure-numpy (or
scipy) reference beside it in `streaming` (tests/test_fast_tier.py and
tests/test_iso2631_streaming.py check that they agree).

A scan over the samples of a record, e.g. the peaks of its positive excursions, is a few
numpy calls per chunk in array form, each on few samples for the fast tier's many small
chunks: call overhead, not arithmetic. Compiled, it is one call. ``cache=True`` keeps the
machine code on disk (``__pycache__``): compiled once per install, not per process.
Without numba, `streaming` uses the numpy forms (the same results).
"""

from __future__ import annotations

import importlib.util
import math

HAVE_NUMBA = importlib.util.find_spec("numba") is not None


def compiled(fn):
    """``fn`` compiled on its first call (numba imported then, not with this module: ~0.5 s
    that a process without the fast tier does not pay); None without numba."""
    if not HAVE_NUMBA:
        return None
    jitted = None

    def call(*args):
        nonlocal jitted
        if jitted is None:
            import numba

            jitted = numba.njit(cache=True, nogil=True)(fn)
        return jitted(*args)

    call.__doc__ = fn.__doc__
    return call


def _spine_accumulate(response, records, closed, open_peak):  # pragma: no cover - compiled
    """`BatchSpineDose.accumulate` in place: for each column c of ``response`` (n, m),
    record ``records[c]``'s closed peaks^6 (``closed``) and open excursion (``open_peak``)."""
    n, m = response.shape
    for c in range(m):
        r = records[c]
        old_open = open_peak[r]
        added = 0.0
        peak = 0.0
        in_run = False
        continued = False
        for t in range(n):
            x = response[t, c]
            if x > 0.0:
                if not in_run:
                    in_run = True
                    peak = x
                    if t == 0:
                        # a run at the chunk's start continues the excursion left open
                        peak = max(peak, old_open)
                        continued = True
                elif x > peak:
                    peak = x
            elif in_run:
                added += math.pow(peak, 6.0)
                in_run = False
        if old_open > 0.0 and not continued:
            added += math.pow(old_open, 6.0)
        closed[r] += added
        open_peak[r] = peak if in_run else 0.0


def _sosfilt(sos, x, zi):  # pragma: no cover - compiled
    """``scipy.signal.sosfilt(sos, x, axis=0, zi=zi)`` in place: ``x`` (n_samples, n_signals)
    becomes the filtered signals, ``zi`` (n_sections, 2, n_signals) the final states. The
    same floats as scipy's: its direct form II transposed, term for term in its order
    (scipy/signal/_sosfilt.pyx), without fused multiply-adds (numba does not contract).
    One call instead of scipy's validation, axis moves and copies, which at the 50
    samples of an env step cost 25-30 us a call, many times the arithmetic."""
    n, m = x.shape
    n_sections = sos.shape[0]
    for i in range(m):
        for t in range(n):
            x_cur = x[t, i]
            for s in range(n_sections):
                x_new = sos[s, 0] * x_cur + zi[s, 0, i]
                zi[s, 0, i] = sos[s, 1] * x_cur - sos[s, 4] * x_new + zi[s, 1, i]
                zi[s, 1, i] = sos[s, 2] * x_cur - sos[s, 5] * x_new
                x_cur = x_new
            x[t, i] = x_cur


spine_accumulate = compiled(_spine_accumulate)
sosfilt = compiled(_sosfilt)
