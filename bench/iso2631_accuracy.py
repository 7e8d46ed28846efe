"""Accuracy of the digital ISO 2631 filters: worst gain error against the analog formulas.

Prints, per weighting and sample rate, the largest relative deviation of the digital gain from
the ISO 2631-1 gain over the weighting's band (0.5-80 Hz; Wf 0.1-0.5 Hz) for

- ``matched``: the filter :func:`hislo_env.iso2631.weight` uses;
- ``bilinear``: for comparison, one bilinear biquad per stage pre-warped at the stage's own
  corner frequency;

plus the lowest accepted rate, the time lead of the digital filter over the analog one
(fitted to the phase difference), and the ISO 2631-5 recursive-vs-FFT dose difference on
random shock records. ``docs/iso2631.md`` quotes this output.

Run: ``python bench/iso2631_accuracy.py`` (``--json`` for machine-readable output).
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from scipy import signal

from hislo_env.iso2631 import WEIGHTINGS, acceleration_dose, minimum_fs_hz
from hislo_env.iso2631.digital import analog_response, digital_sos, gain_error
from hislo_env.iso2631.signals import shock_record
from hislo_env.iso2631.spine import SPINE_BAND_HZ, SPINE_SECTIONS, minimum_sos_fs_hz
from hislo_env.iso2631.weighting import weighting_sections

RATES_HZ = (250.0, 300.0, 320.0, 400.0, 500.0, 1000.0, 2000.0)
WF_RATES_HZ = (2.0, 2.5, 5.0, 10.0, 100.0, 1000.0)


def bilinear_error(sections, fs_hz, band_hz):
    """Worst gain error of per-stage bilinear biquads pre-warped at each stage's corner."""
    rows = []
    for section in sections:
        corner_rad_s = np.sqrt(section.den[-1])
        k = corner_rad_s / np.tan(corner_rad_s / (2 * fs_hz))
        b, a = signal.bilinear(section.num, section.den, fs=k / 2)
        rows.append(np.concatenate([np.pad(b, (3 - b.size, 0)), a]))
    f_hz = np.geomspace(*band_hz, 400)
    _, digital = signal.sosfreqz(np.array(rows), worN=f_hz, fs=fs_hz)
    return float(np.max(np.abs(np.abs(digital) / np.abs(analog_response(sections, f_hz)) - 1)))


def lead_samples(sections, fs_hz, band_hz):
    """Time lead (samples) of the digital filter fitted to its phase difference, and the residual (deg)."""
    f_hz = np.geomspace(*band_hz, 400)
    _, digital = signal.sosfreqz(digital_sos(sections, fs_hz, band_hz[1]), worN=f_hz, fs=fs_hz)
    phase = np.unwrap(np.angle(digital / analog_response(sections, f_hz)))
    omega = 2 * np.pi * f_hz
    lead_s = np.sum(phase * omega) / np.sum(omega**2)
    return lead_s * fs_hz, float(np.degrees(np.max(np.abs(phase - omega * lead_s))))


def above_band_ratio(sections, fs_hz, band_hz):
    """Largest |H_digital| / |H_analog| between the band top and the Nyquist frequency."""
    f_hz = np.linspace(band_hz[1], 0.999 * fs_hz / 2, 400)
    _, digital = signal.sosfreqz(digital_sos(sections, fs_hz, band_hz[1]), worN=f_hz, fs=fs_hz)
    return float(np.max(np.abs(digital) / np.abs(analog_response(sections, f_hz))))


def measure():
    results = {"weightings": {}, "spine": {}}
    for name, parameters in WEIGHTINGS.items():
        sections, band = weighting_sections(name), parameters.band_hz
        rates = WF_RATES_HZ if name == "Wf" else RATES_HZ
        results["weightings"][name] = {
            "band_hz": band,
            "minimum_fs_hz": minimum_fs_hz(name),
            "matched": {fs: gain_error(sections, fs, band) for fs in rates},
            "bilinear": {fs: bilinear_error(sections, fs, band) for fs in rates},
            "lead_samples": {
                fs: lead_samples(sections, fs, band) for fs in rates if fs >= minimum_fs_hz(name)
            },
            "above_band_ratio": {
                fs: above_band_ratio(sections, fs, band) for fs in rates if fs >= minimum_fs_hz(name)
            },
        }
    rng = np.random.default_rng(2631)
    for fs in (500.0, 1000.0, 2000.0):
        differences = []
        for _ in range(5):
            az = shock_record(rng, fs, duration_s=60.0, n_shocks=40)
            differences.append(acceleration_dose(az, fs, "sos") / acceleration_dose(az, fs, "fft") - 1)
        results["spine"][fs] = {
            "gain_error": gain_error(SPINE_SECTIONS, fs, SPINE_BAND_HZ),
            "lead_samples": lead_samples(SPINE_SECTIONS, fs, SPINE_BAND_HZ),
            "dose_difference_max": float(np.max(np.abs(differences))),
        }
    results["spine_minimum_sos_fs_hz"] = minimum_sos_fs_hz()
    return results


def print_table(results):
    """Markdown tables: worst gain error (matched / bilinear) per sample rate, then leads and ISO 2631-5.

    Leads and above-band ratios are given at 500 / 1000 Hz (Wf: 5 / 100 Hz).
    """
    weightings = results["weightings"]
    for names, rates in ((("Wk", "Wd", "Wc", "We", "Wj"), RATES_HZ), (("Wf",), WF_RATES_HZ)):
        print("| fs (Hz) | " + " | ".join(f"{name} matched / bilinear (%)" for name in names) + " |")
        print("|---" * (len(names) + 1) + "|")
        for fs in rates:
            cells = [
                f"{100 * weightings[n]['matched'][fs]:.3f} / {100 * weightings[n]['bilinear'][fs]:.2f}"
                for n in names
            ]
            print(f"| {fs:g} | " + " | ".join(cells) + " |")
        print()
    print(
        "| weighting | band (Hz) | lowest accepted fs (Hz) | lead in samples (phase residual, deg) "
        "| largest digital/analog gain ratio above the band |"
    )
    print("|---|---|---|---|---|")
    for name, row in weightings.items():
        low, high = row["band_hz"]
        leads = " / ".join(
            f"{row['lead_samples'][fs][0]:.2f} ({row['lead_samples'][fs][1]:.2f})"
            for fs in ((5.0, 100.0) if name == "Wf" else (500.0, 1000.0))
        )
        ratios = " / ".join(
            f"{row['above_band_ratio'][fs]:.2f}" for fs in ((5.0, 100.0) if name == "Wf" else (500.0, 1000.0))
        )
        print(f"| {name} | {low:g}-{high:g} | {row['minimum_fs_hz']:.1f} | {leads} | {ratios} |")
    print()
    print(f"ISO 2631-5 recursive filter (lowest accepted fs {results['spine_minimum_sos_fs_hz']:.1f} Hz):")
    print()
    print(
        "| fs (Hz) | gain error 0.5-80 Hz (%) | lead (samples) "
        "| dose difference to FFT, max of 5 shock records (%) |"
    )
    print("|---|---|---|---|")
    for fs, row in results["spine"].items():
        print(
            f"| {fs:g} | {100 * row['gain_error']:.3f} | "
            f"{row['lead_samples'][0]:.2f} | {100 * row['dose_difference_max']:.4f} |"
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON instead of the table")
    args = parser.parse_args()
    results = measure()
    if args.json:
        print(json.dumps(results, indent=2, default=str))
    else:
        print_table(results)


if __name__ == "__main__":
    main()
