"""Input validation shared by the iso2631 functions: errors name the argument and the bad value."""

from __future__ import annotations

import numpy as np


def positive_number(value: float, name: str) -> float:
    """Return ``value`` as a float, or raise ValueError unless it is finite and > 0."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a positive number, got {value!r}") from exc
    if not np.isfinite(number) or number <= 0.0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return number


def choice(value: str, name: str, allowed) -> str:
    """Return ``value`` if it is one of ``allowed``, else raise ValueError listing the options."""
    if value not in allowed:
        options = ", ".join(repr(option) for option in allowed)
        raise ValueError(f"{name} must be one of {options}, got {value!r}")
    return value


def signal_array(values, name: str, ndims: tuple[int, ...] = (1, 2)) -> np.ndarray:
    """Return ``values`` as a float64 array of a permitted dimensionality with only finite samples.

    Refuses ragged or non-numeric input (strings, objects, booleans, complex numbers), empty
    arrays and NaN or infinite samples; the message names the argument and, for a non-finite
    sample, its index.
    """
    try:
        array = np.asarray(values)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} is not a numeric array: {exc}") from exc
    if array.dtype.kind not in "iuf":
        raise ValueError(f"{name} must hold real numbers, got an array of dtype {array.dtype}")
    if array.ndim not in ndims:
        wanted = " or ".join(f"{n}-D" for n in ndims)
        raise ValueError(f"{name} must be {wanted}, got shape {array.shape}")
    if array.size == 0:
        raise ValueError(f"{name} is empty (shape {array.shape})")
    array = array.astype(np.float64, copy=False)
    finite = np.isfinite(array)
    if not finite.all():
        index = tuple(int(i) for i in np.argwhere(~finite)[0])
        where = index[0] if len(index) == 1 else index
        raise ValueError(
            f"{name} contains {array[index]} at index {where}; only finite samples can be evaluated"
        )
    return array
