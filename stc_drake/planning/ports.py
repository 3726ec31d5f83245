"""Reading a system's input ports safely."""

import numpy as np


def eval_finite_inputs(system, context, ports, optional=None):
    """The values of `ports`, each checked to be finite, and of `optional` ones.

    Args:
        system: The system the ports belong to, named in the error.
        context: A context of `system`.
        ports: Its input ports to evaluate.
        optional: One more input port, or a tuple of them, which may be left unconnected; None
            for none.

    Returns:
        The ports' values, in the order of `ports`; then each optional one's value, or None when
        it is not connected.

    Raises:
        ValueError: Naming the first port that holds NaN or ±inf.
    """
    optional = () if optional is None else optional if isinstance(optional, tuple) else (optional,)
    connected = [port for port in optional if port.HasValue(context)]
    evaluated = tuple(ports) + tuple(connected)
    values = [port.Eval(context) for port in evaluated]
    if values and not np.isfinite(np.concatenate(values)).all():
        port, value = next((port, value) for port, value in zip(evaluated, values) if not np.isfinite(value).all())
        raise ValueError(f"{system.get_name()}: input '{port.get_name()}' is not finite: {value}")
    by_port = dict(zip((port.get_index() for port in evaluated), values))
    return values[:len(ports)] + [by_port.get(port.get_index()) for port in optional]


EXTERNAL_FORCE_SIZES = (3, 6)  # a force f, or a spatial force [τ; f]


def check_external_force_size(size):
    """Checks the component count of an `end_effector_external_force` input port.

    Args:
        size: The number of components: 3 (a force f, N) or 6 (a spatial force [τ; f], N·m and N).

    Raises:
        ValueError: If `size` is neither 3 nor 6.
    """
    if size not in EXTERNAL_FORCE_SIZES:
        raise ValueError(f"end_effector_external_force: takes 3 components (a force, N) or 6 (a spatial "
                         f"force [τ; f], N·m and N), not {size}")


def spatial_force(value):
    """[τ; f] (world frame) of an external force input of 3 (f) or 6 ([τ; f]) components.

    Args:
        value: The input's value: f (N), or [τ; f] (N·m, N).

    Returns:
        The spatial force [τ; f] (N·m, N); τ = 0 for a force f.
    """
    value = np.asarray(value, dtype=float)
    return value if value.size == 6 else np.concatenate([np.zeros(3), value])
