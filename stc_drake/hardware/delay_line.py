"""Messages on their way, as numbers in a LeafSystem's discrete state: a line of records, each
due a whole number of control periods after it arrived (a wire's latency, in the Context)."""

import numpy as np

EMPTY = -1.0  # the due period of a free slot


class DelayLine:
    """`slots` records of `size` numbers, held as one vector: per slot its due period (EMPTY
    for a free one), then the record.

    Args:
        slots: How many records can be on their way at once (a latency of L periods needs L + 1).
        size: How many numbers a record has.
    """

    def __init__(self, slots: int, size: int):
        self.slots, self.size = int(slots), int(size)

    def initial(self) -> np.ndarray:
        """The vector of a line with nothing on it."""
        values = np.zeros((self.slots, 1 + self.size))
        values[:, 0] = EMPTY
        return values.ravel()

    def push(self, values: np.ndarray, due: int, record: np.ndarray) -> np.ndarray:
        """The line with `record` on it, due at period `due`, in a free slot (or the soonest
        due one's, which it outlives)."""
        line = np.array(values, dtype=float).reshape(self.slots, 1 + self.size)
        free = np.flatnonzero(line[:, 0] == EMPTY)
        slot = free[0] if free.size else int(np.argmin(line[:, 0]))
        line[slot, 0], line[slot, 1:] = float(due), record
        return line.ravel()

    def take_due(self, values: np.ndarray, period: int) -> tuple[np.ndarray | None, np.ndarray]:
        """(the latest-due record of those due by `period`, or None; the line without them)."""
        line = np.array(values, dtype=float).reshape(self.slots, 1 + self.size)
        due = (line[:, 0] != EMPTY) & (line[:, 0] <= period)
        if not np.any(due):
            return None, line.ravel()
        latest = line[due][np.argmax(line[due, 0]), 1:].copy()
        line[due, 0] = EMPTY
        return latest, line.ravel()
