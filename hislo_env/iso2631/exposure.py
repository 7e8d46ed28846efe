"""Seat-pan exposure of a seated operator: ISO 2631-1 health and comfort, Directive 2002/44/EC.

:func:`seat_exposure` weights three seat-pan records (x, y: Wd; z: Wk) and returns a
:class:`SeatExposure` with everything a report needs.

Readings and conventions used:

- Multiplying factors: ``purpose="health"`` uses kx = ky = 1.4, kz = 1, ``purpose="comfort"``
  1, 1, 1. They set each axis' ``k``, the total value ``a_v`` and the total VDV. The health
  guidance and the Directive always use 1.4, 1.4, 1, whatever the purpose, and are assessed
  on the highest of ``1.4 a_wx, 1.4 a_wy, a_wz`` (not the vector sum).
- Daily exposure: the record stands for the whole daily exposure ``exposure_hours``, so
  ``A(8) = a_w sqrt(T / 8 h)`` and ``VDV_day = VDV (T / T_record)^(1/4)``.
- Health guidance caution zone (ISO 2631-1 Annex B, read off its figure): 0.45-0.9 m/s^2 at
  8 h on the ``a_w sqrt(T) = constant`` line, which is the same as comparing A(8) with
  0.45-0.9 m/s^2; 8.5-17 m/s^1.75 for the daily VDV. Some readings give 0.47-0.93 m/s^2;
  this module uses 0.45-0.9. A value on a boundary counts as within the zone.
- Comfort (ISO 2631-1 Annex C) is read for ``a_v``; its bands overlap, so every band that
  contains the value is returned. A boundary value belongs to every band it bounds (0.315 m/s^2
  is both "not uncomfortable" and "a little uncomfortable"). Annex C expects the comfort factors;
  with ``purpose="health"`` the reading is indicative only.
- Directive 2002/44/EC: action value A(8) = 0.5 m/s^2 or VDV = 9.1 m/s^1.75, limit value
  A(8) = 1.15 m/s^2 or VDV = 21 m/s^1.75; "exceeded" means strictly above.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ._checks import choice, positive_number, signal_array
from .metrics import crest_factor, mtvv, rms, total_value, vdv
from .weighting import weight

SEAT_WEIGHTINGS = ("Wd", "Wd", "Wk")
"""Weightings of the seat-pan x, y and z axes."""
K_FACTORS = {"health": (1.4, 1.4, 1.0), "comfort": (1.0, 1.0, 1.0)}
"""Multiplying factors kx, ky, kz for a seated person, by purpose."""

CAUTION_ZONE_A8_MPS2 = (0.45, 0.9)
"""Health guidance caution zone bounds for A(8), i.e. for a_w at 8 h on the sqrt(T) line."""
CAUTION_ZONE_VDV = (8.5, 17.0)
"""Health guidance caution zone bounds for the daily VDV (m/s^1.75)."""
DIRECTIVE_A8_MPS2 = {"action": 0.5, "limit": 1.15}
"""Directive 2002/44/EC whole-body action and limit values for A(8)."""
DIRECTIVE_VDV = {"action": 9.1, "limit": 21.0}
"""Directive 2002/44/EC whole-body action and limit values for the VDV (m/s^1.75)."""

COMFORT_BANDS = (
    ("not uncomfortable", 0.0, 0.315),
    ("a little uncomfortable", 0.315, 0.63),
    ("fairly uncomfortable", 0.5, 1.0),
    ("uncomfortable", 0.8, 1.6),
    ("very uncomfortable", 1.25, 2.5),
    ("extremely uncomfortable", 2.0, math.inf),
)
"""ISO 2631-1 Annex C reactions and their overlapping ranges of a_v (m/s^2)."""

_AXES = ("x", "y", "z")
_TAU_S = 1.0
_EIGHT_HOURS_S = 8.0 * 3600.0


def comfort_reactions(a_v_mps2: float) -> tuple[str, ...]:
    """Every ISO 2631-1 Annex C reaction whose a_v range (m/s^2, boundaries included) holds the value."""
    value = float(a_v_mps2)
    if not value >= 0.0:
        raise ValueError(f"a_v_mps2 must be a non-negative number, got {a_v_mps2!r}")
    return tuple(label for label, low, high in COMFORT_BANDS if low <= value <= high)


def caution_zone(value: float, zone: tuple[float, float]) -> str:
    """``"below"``, ``"within"`` (boundaries included) or ``"above"`` the health caution ``zone``."""
    low, high = zone
    return "below" if value < low else "above" if value > high else "within"


def directive_status(value: float, limits: dict[str, float]) -> str:
    """Position against Directive 2002/44/EC ``limits`` (``{"action": ..., "limit": ...}``)."""
    if value > limits["limit"]:
        return "limit value exceeded"
    if value > limits["action"]:
        return "action value exceeded"
    return "below action value"


@dataclass(frozen=True)
class AxisExposure:
    """Results of one seat-pan axis.

    Attributes: ``axis`` ("x", "y", "z"); ``weighting`` ("Wd" or "Wk"); ``k`` the multiplying
    factor of the chosen purpose; ``a_w`` weighted r.m.s. (m/s^2); ``vdv`` (m/s^1.75) of the
    record; ``mtvv_linear`` and ``mtvv_exponential`` (m/s^2, tau = 1 s, see
    :func:`~hislo_env.iso2631.metrics.running_rms`); ``crest_factor`` (NaN for a zero record).
    """

    axis: str
    weighting: str
    k: float
    a_w: float
    vdv: float
    mtvv_linear: float
    mtvv_exponential: float
    crest_factor: float


def _dominant(values) -> tuple[float, str]:
    """Largest of the health-weighted axis values and the axis it comes from."""
    weighted = [k * v for k, v in zip(K_FACTORS["health"], values, strict=True)]
    index = int(np.argmax(weighted))
    return weighted[index], _AXES[index]


@dataclass(frozen=True)
class SeatExposure:
    """Seat-pan vibration exposure from one record (see the module docstring for the readings).

    Attributes: ``purpose``; ``fs_hz``; ``duration_s`` of the record; ``exposure_hours`` of
    daily exposure; ``axes`` (x, y, z :class:`AxisExposure`); ``a_v`` vibration total value
    (m/s^2, purpose factors); ``vdv_total`` (m/s^1.75, purpose factors, of the record);
    ``comfort`` Annex C reactions of ``a_v``; ``a8`` daily exposure A(8) (m/s^2) from the
    highest of 1.4 a_wx, 1.4 a_wy, a_wz, which comes from axis ``a8_axis``; ``vdv_daily``
    (m/s^1.75) the same for the VDV extrapolated to the daily exposure, from ``vdv_axis``;
    ``caution_zone_a8`` and ``caution_zone_vdv`` ("below", "within", "above");
    ``directive_a8`` and ``directive_vdv`` (Directive 2002/44/EC status strings).
    """

    purpose: str
    fs_hz: float
    duration_s: float
    exposure_hours: float
    axes: tuple[AxisExposure, AxisExposure, AxisExposure]
    a_v: float
    vdv_total: float
    comfort: tuple[str, ...]
    a8: float
    a8_axis: str
    vdv_daily: float
    vdv_axis: str
    caution_zone_a8: str
    caution_zone_vdv: str
    directive_a8: str
    directive_vdv: str

    def to_dict(self) -> dict:
        """Plain dict of floats, strings and lists; a NaN (crest factor of a zero axis) becomes None."""

        def plain(value):
            if isinstance(value, dict):
                return {key: plain(item) for key, item in value.items()}
            if isinstance(value, (list, tuple)):
                return [plain(item) for item in value]
            if isinstance(value, float) and not math.isfinite(value):
                return None
            return value

        return plain(asdict(self))

    def __str__(self) -> str:
        lines = [
            f"Seat exposure ({self.purpose}): record {self.duration_s:.1f} s at {self.fs_hz:g} Hz, "
            f"daily exposure {self.exposure_hours:g} h",
            f"{'axis':<5}{'weight':<8}{'k':>5}{'a_w m/s2':>11}{'VDV m/s1.75':>13}"
            f"{'MTVV lin':>10}{'MTVV exp':>10}{'crest':>8}",
        ]
        for a in self.axes:
            lines.append(
                f"{a.axis:<5}{a.weighting:<8}{a.k:>5.2f}{a.a_w:>11.4f}{a.vdv:>13.4f}"
                f"{a.mtvv_linear:>10.4f}{a.mtvv_exponential:>10.4f}{a.crest_factor:>8.2f}"
            )
        low, high = CAUTION_ZONE_A8_MPS2
        vdv_low, vdv_high = CAUTION_ZONE_VDV
        lines += [
            f"vibration total value a_v = {self.a_v:.4f} m/s2 (total VDV {self.vdv_total:.4f} m/s1.75)",
            f"comfort (ISO 2631-1 Annex C): {', '.join(self.comfort)}",
            f"A(8) = {self.a8:.4f} m/s2 (axis {self.a8_axis}): {self.caution_zone_a8} the caution zone "
            f"{low}-{high} m/s2; Directive: {self.directive_a8}",
            f"VDV({self.exposure_hours:g} h) = {self.vdv_daily:.4f} m/s1.75 (axis {self.vdv_axis}): "
            f"{self.caution_zone_vdv} the caution zone {vdv_low}-{vdv_high} m/s1.75; "
            f"Directive: {self.directive_vdv}",
        ]
        return "\n".join(lines)


def seat_exposure(
    ax, ay, az, fs_hz: float, *, exposure_hours: float = 8.0, purpose: str = "health"
) -> SeatExposure:
    """Evaluate seat-pan accelerations ``ax``, ``ay``, ``az`` (m/s^2, 1-D, equal length).

    The records are weighted with Wd, Wd, Wk from a zero initial state (see
    :func:`~hislo_env.iso2631.weighting.weight`); all quantities cover the whole record,
    start-up included. ``exposure_hours`` is the daily exposure the record stands for.
    """
    fs = positive_number(fs_hz, "fs_hz")
    hours = positive_number(exposure_hours, "exposure_hours")
    k_factors = K_FACTORS[choice(purpose, "purpose", tuple(K_FACTORS))]
    records = [
        signal_array(values, name, ndims=(1,))
        for values, name in zip((ax, ay, az), ("ax", "ay", "az"), strict=True)
    ]
    if len({record.size for record in records}) > 1:
        raise ValueError(f"ax, ay and az must have equal lengths, got {[record.size for record in records]}")
    duration_s = records[0].size / fs

    axes = []
    for name, record, weighting, k in zip(_AXES, records, SEAT_WEIGHTINGS, k_factors, strict=True):
        aw = weight(record, fs, weighting)
        axes.append(
            AxisExposure(
                axis=name,
                weighting=weighting,
                k=k,
                a_w=float(rms(aw)),
                vdv=float(vdv(aw, fs)),
                mtvv_linear=float(mtvv(aw, fs, _TAU_S, "linear")),
                mtvv_exponential=float(mtvv(aw, fs, _TAU_S, "exponential")),
                crest_factor=float(crest_factor(aw)),
            )
        )
    return assemble_exposure(tuple(axes), fs, duration_s, hours, purpose)


def assemble_exposure(
    axes: tuple[AxisExposure, ...], fs: float, duration_s: float, hours: float, purpose: str
) -> SeatExposure:
    """The whole-record readings from the three axes' results (shared by `seat_exposure`
    and the streaming evaluation of `hislo-wbv`)."""
    k_factors = K_FACTORS[purpose]
    exposure_s = hours * 3600.0
    a_v = total_value([a.a_w for a in axes], k_factors)
    a_w_max, a8_axis = _dominant([a.a_w for a in axes])
    vdv_max, vdv_axis = _dominant([a.vdv for a in axes])
    a8 = a_w_max * math.sqrt(exposure_s / _EIGHT_HOURS_S)
    vdv_daily = vdv_max * (exposure_s / duration_s) ** 0.25
    return SeatExposure(
        purpose=purpose,
        fs_hz=fs,
        duration_s=duration_s,
        exposure_hours=hours,
        axes=tuple(axes),
        a_v=a_v,
        vdv_total=total_value([a.vdv for a in axes], k_factors, exponent=4.0),
        comfort=comfort_reactions(a_v),
        a8=a8,
        a8_axis=a8_axis,
        vdv_daily=vdv_daily,
        vdv_axis=vdv_axis,
        caution_zone_a8=caution_zone(a8, CAUTION_ZONE_A8_MPS2),
        caution_zone_vdv=caution_zone(vdv_daily, CAUTION_ZONE_VDV),
        directive_a8=directive_status(a8, DIRECTIVE_A8_MPS2),
        directive_vdv=directive_status(vdv_daily, DIRECTIVE_VDV),
    )
