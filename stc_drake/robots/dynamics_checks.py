"""Checking a faster route to a plant's dynamics against the plant's own numbers, when built."""

import numpy as np

DYNAMICS_TOLERANCE = 1e-9  # of a term's largest entry (at least 1): how nearly a faster route gives the plant's


def require_same_term(term: str, expected, got, route: str) -> None:
    """Checks that a faster route gives the plant's `term` to DYNAMICS_TOLERANCE.

    Args:
        term: What is compared, e.g. "mass matrix".
        expected: The plant's own value.
        got: The route's.
        route: What the route is, named in the error.

    Raises:
        RuntimeError: Naming the term, the entry that differs most and both whole values, if
            they differ.
    """
    expected, got = np.asarray(expected, dtype=float), np.asarray(got, dtype=float)
    difference = np.abs(got - expected)
    if np.max(difference) <= DYNAMICS_TOLERANCE * max(1.0, float(np.max(np.abs(expected)))):
        return
    worst = np.unravel_index(np.argmax(difference), difference.shape)
    raise RuntimeError(
        f"{route} does not give the plant's {term}: at {tuple(map(int, worst))} the plant's is "
        f"{float(expected[worst])!r} and the route's {float(got[worst])!r}; the plant's is {expected.tolist()}, "
        f"the route's {got.tolist()}")
