"""The wire's timing as a listener on it sees it, by the wall clock: how long after a status
arrives the command answering it does, and how evenly the commands come.

It listens on the bus itself (its own subscriptions, served where the diagram pumps the bus),
so it sees the planner as the wire does: the transport, the planner's period tick, its solve
and its publishing, each message timed when the bus is pumped. Only a run paced at real time
(`stc-drake plan`, `--realtime`) gives periods of wall time that mean anything; the latencies
mean the planner's reaction in any run.
"""

import struct
import time
from collections.abc import Callable

import numpy as np
from pydrake.lcm import DrakeLcmInterface

from stc_drake.config.wire import WireConfig
from stc_drake.hardware.messages import answered_status, header

PERCENTILES = (50.0, 99.0)


def spread(values) -> dict[str, float]:
    """p50, p99 and the largest of `values` (0 for none), as `p50`, `p99`, `max`."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return {"p50": 0.0, "p99": 0.0, "max": 0.0}
    p50, p99 = np.percentile(values, PERCENTILES)
    return {"p50": float(p50), "p99": float(p99), "max": float(values.max())}


class WireClock:
    """Wall-clock times of the statuses and commands on a bus (s, `clock`'s): an instrument beside
    the diagram, as the bench's timers are, not state of the simulation (nothing in the diagram
    reads it, and the wall clock is no part of a run's Context). It times one run: it keeps its
    subscriptions for the bus's life, so a second run on the same bus takes a clock of its own on
    a bus of its own.

    Attributes:
        latencies: For each status answered, from its arrival to that of the first command
            answering it (s).
        command_intervals: Between successive commands' arrivals (s).
    """

    def __init__(self, lcm: DrakeLcmInterface, wire: WireConfig, period: float, *, paced: bool,
                 clock: Callable[[], float] = time.perf_counter):
        self._clock, self._period, self._paced = clock, float(period), paced
        self._status_arrivals: dict[int, float] = {}  # of the statuses not yet answered
        self._last_answered = 0
        self._last_command: float | None = None
        self.latencies: list[float] = []
        self.command_intervals: list[float] = []
        self._subscriptions = [lcm.Subscribe(wire.status_channel, self._on_status),
                               lcm.Subscribe(wire.command_channel, self._on_command)]

    def _on_status(self, data: bytes) -> None:
        try:
            sequence = header(data)[1]
        except struct.error:  # too short to be a status: the station refuses it, and it times nothing
            return
        self._status_arrivals.setdefault(sequence, self._clock())

    def _on_command(self, data: bytes) -> None:
        now = self._clock()
        try:
            answered = answered_status(data)
        except struct.error:  # too short to be a command: the robot refuses it, and it times nothing
            return
        arrival = self._status_arrivals.get(answered)
        if arrival is not None and answered > self._last_answered:
            self._last_answered = answered
            self.latencies.append(now - arrival)
            for sequence in [sequence for sequence in self._status_arrivals if sequence <= answered]:
                del self._status_arrivals[sequence]
        if self._last_command is not None:
            self.command_intervals.append(now - self._last_command)
        self._last_command = now

    def figures(self) -> dict:
        """`latency` and, for a run `paced` at real time, `jitter` (each p50, p99, max, in s; the
        jitter is how far each interval between commands lies from the control period; a run
        not paced has none), and `deadlines_missed` (statuses answered later than one period
        after they arrived)."""
        figures = {"latency": spread(self.latencies)}
        if self._paced:
            figures["jitter"] = spread(np.abs(np.asarray(self.command_intervals) - self._period))
        figures["deadlines_missed"] = int(np.count_nonzero(np.asarray(self.latencies) > self._period))
        return figures
