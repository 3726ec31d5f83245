"""Reading a system's input ports safely."""

import numpy as np


def eval_finite_inputs(system, context, ports):
    """The values of `ports`; raises ValueError naming the first that holds NaN or ±inf."""
    values = [port.Eval(context) for port in ports]
    with np.errstate(over="ignore", invalid="ignore"):  # an overflowing sum is only a hint
        total = sum(value.sum() for value in values)
    if not np.isfinite(total):  # one cheap test per call; the loop says which port
        for port, value in zip(ports, values):
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{system.get_name()}: input '{port.get_name()}' is not finite: {value}")
    return values
