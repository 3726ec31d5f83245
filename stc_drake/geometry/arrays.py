"""Checking the arrays a public function is given: their shape and that every entry is finite,
with one ValueError that names the argument, what it stands for, and what was given."""

import math

import numpy as np
from numpy.typing import ArrayLike


def checked_vector(value: ArrayLike, size: int, what: str, meaning: str, *, at_least: bool = False) -> np.ndarray:
    """`value` as a float vector of `size` entries (or more, `at_least`), every entry finite.

    Args:
        value: The argument as given.
        size: How many entries it must have.
        what: The function and argument, as the message names them (`StcQp.solve: q`).
        meaning: What the argument stands for, with its units (`the configuration q in m and rad`).
        at_least: Take more entries than `size` too (for a function that ignores the rest).

    Returns:
        The vector (`value` itself where it is one already).

    Raises:
        ValueError: "WHAT must have shape (5,) (MEANING), got (6,)" (or "at least 2 entries"),
            or naming the first entry that is NaN or ±inf, or saying that `value` is no numbers.
    """
    expected = f"at least {size} entries" if at_least else f"shape ({size},)"
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be numbers of {expected} ({meaning}), got {value!r}") from None
    if array.ndim != 1 or (array.size < size if at_least else array.size != size):
        raise ValueError(f"{what} must have {expected} ({meaning}), got {array.shape}")
    finite = np.isfinite(array)
    if not finite.all():
        entry = int(np.argmin(finite))
        raise ValueError(f"{what} must be finite ({meaning}), got {array[entry]} at entry {entry}")
    return array


def checked_number(value: float, what: str, meaning: str) -> float:
    """`value` as a finite float.

    Args:
        value: The argument as given.
        what: The function and argument, as the message names them.
        meaning: What the argument stands for, with its units.

    Returns:
        The float.

    Raises:
        ValueError: If `value` is not a finite number.
    """
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number ({meaning}), got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{what} must be finite ({meaning}), got {number}")
    return number
