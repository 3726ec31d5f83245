"""Checks of the wire's settings (`config.wire`), each raising ValueError with one message that
names the field."""

import math

from stc_drake.config.simulation import FaultsConfig
from stc_drake.config.wire import LcmBusConfig, WireConfig

LCM_SCHEMES = ("memq://", "udpm://", "tcpq://", "file://")


def check_lcm_buses(buses: dict[str, LcmBusConfig]) -> None:
    """Raises ValueError for a bus whose URL names no LCM provider Drake knows."""
    for name, bus in buses.items():
        if not bus.lcm_url.startswith(LCM_SCHEMES):
            raise ValueError(f"lcm_buses.{name}.lcm_url must begin with one of {', '.join(LCM_SCHEMES)}, "
                             f"got '{bus.lcm_url}'")


def check_wire_config(wire: WireConfig, buses: dict[str, LcmBusConfig]) -> None:
    """Raises ValueError naming the first field of `wire` out of range, or a bus it names that
    `buses` lacks."""
    if wire.bus not in buses:
        raise ValueError(f"wire.bus: no bus '{wire.bus}' in lcm_buses (it has {', '.join(buses) or 'none'})")
    if not wire.status_channel or not wire.command_channel or wire.status_channel == wire.command_channel:
        raise ValueError(f"wire.status_channel and wire.command_channel must be two different names, got "
                         f"'{wire.status_channel}' and '{wire.command_channel}'")
    for name in ("max_status_age_periods", "command_lifetime_periods"):
        value = getattr(wire, name)
        if not (math.isfinite(value) and value > 1.0):
            raise ValueError(f"wire.{name} must be more than one control period, got {value}")
    for name in ("jump_position", "jump_angle_deg", "first_status_timeout"):
        value = getattr(wire, name)
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"wire.{name} must be finite and > 0, got {value}")


def check_wire_faults(faults: FaultsConfig) -> None:
    """Raises ValueError naming the first field of `faults.wire` out of range."""
    wire = faults.wire
    for name in ("drop_commands", "drop_status"):
        outage = getattr(wire, name)
        for key in ("time", "duration"):
            value = getattr(outage, key)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"simulation.faults.wire.{name}.{key} must be ≥ 0 (s), got {value}")
    for name in ("status_latency_periods", "command_latency_periods"):
        latency = getattr(wire, name)
        if isinstance(latency, bool) or not (isinstance(latency, int) and latency >= 0):
            raise ValueError(f"simulation.faults.wire.{name} must be a whole number ≥ 0, got {latency}")
