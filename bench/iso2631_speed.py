"""Speed of the ISO 2631 code on one core.

- offline: time to weight ``--hours`` (default 8) of triaxial seat data at 1 kHz (Wd, Wd, Wk),
  and the full :func:`~hislo_env.iso2631.seat_exposure` of the same record (weighting, r.m.s.,
  VDV, linear and exponential MTVV, crest factor);
- streaming: cost of one :meth:`StreamingWeighting.process` call for 3 axes (and of one
  :meth:`StreamingSpineDose.process` call) at chunk sizes 1, 10, 20, 50, in microseconds per
  call and per sample.

Run: ``python bench/iso2631_speed.py`` (``--json`` for machine-readable output, ``--hours 1``
for a quicker run). BLAS/OpenMP pools are limited to one thread before numpy loads; the
filters themselves are single-threaded anyway.
"""

import os

os.environ["OMP_NUM_THREADS"] = "1"
os.environ["OPENBLAS_NUM_THREADS"] = "1"
os.environ["MKL_NUM_THREADS"] = "1"

import argparse
import json
import time

import numpy as np

from hislo_env.iso2631 import StreamingSpineDose, StreamingWeighting, seat_exposure, weight
from hislo_env.iso2631.exposure import SEAT_WEIGHTINGS

FS_HZ = 1000.0
CHUNK_SIZES = (1, 10, 20, 50)


def offline(hours: float) -> dict:
    rng = np.random.default_rng(0)
    axes = [rng.standard_normal(int(hours * 3600 * FS_HZ)) for _ in range(3)]
    start = time.perf_counter()
    for record, name in zip(axes, SEAT_WEIGHTINGS, strict=True):
        weight(record, FS_HZ, name)
    weighting_s = time.perf_counter() - start
    start = time.perf_counter()
    seat_exposure(*axes, FS_HZ, exposure_hours=hours)
    exposure_s = time.perf_counter() - start
    return {
        "hours": hours,
        "samples_per_axis": axes[0].size,
        "weight_s": weighting_s,
        "seat_exposure_s": exposure_s,
    }


def per_call_us(process, chunk, calls: int, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            process(chunk)
        best = min(best, time.perf_counter() - start)
    return best / calls * 1e6


def streaming(calls: int) -> list[dict]:
    rng = np.random.default_rng(1)
    weighting, spine = StreamingWeighting(FS_HZ), StreamingSpineDose(FS_HZ)
    rows = []
    for size in CHUNK_SIZES:
        chunk = rng.standard_normal((size, 3))
        weighting_us = per_call_us(weighting.process, chunk, calls)
        spine_us = per_call_us(spine.process, chunk[:, 2], calls)
        rows.append(
            {
                "chunk": size,
                "weighting_us_per_call": weighting_us,
                "weighting_us_per_sample": weighting_us / size,
                "spine_us_per_call": spine_us,
                "spine_us_per_sample": spine_us / size,
            }
        )
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--hours", type=float, default=8.0, help="record length for the offline timing (default 8)"
    )
    parser.add_argument(
        "--calls", type=int, default=20000, help="process() calls per chunk size (default 20000)"
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of the table")
    args = parser.parse_args()
    results = {"offline": offline(args.hours), "streaming": streaming(args.calls)}
    if args.json:
        print(json.dumps(results, indent=2))
        return
    o = results["offline"]
    print(f"offline, {o['hours']:g} h x 3 axes at {FS_HZ:g} Hz ({o['samples_per_axis']:,} samples per axis):")
    print(f"  weight (Wd, Wd, Wk):  {o['weight_s']:.2f} s")
    print(f"  seat_exposure (all):  {o['seat_exposure_s']:.2f} s")
    print("streaming process() cost (best of 3):")
    print(
        f"  {'chunk':>5}  {'weighting us/call':>17}  "
        f"{'us/sample':>9}  {'spine us/call':>13}  {'us/sample':>9}"
    )
    for row in results["streaming"]:
        print(
            f"  {row['chunk']:>5}  {row['weighting_us_per_call']:>17.1f}  "
            f"{row['weighting_us_per_sample']:>9.2f}  "
            f"{row['spine_us_per_call']:>13.1f}  {row['spine_us_per_sample']:>9.2f}"
        )


if __name__ == "__main__":
    main()
