"""Every exception and warning class of stc-drake, in one place.

A scenario is checked once, when it is resolved (`stc_drake.simulation.resolve`):
what cannot be run raises ScenarioError there, with a message naming the field at
fault. The warnings are filterable by class.
"""


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the offending field."""


class SweepError(ValueError):
    """A sweep spec that cannot be run; the message names the key at fault."""


class MeshError(ValueError):
    """A mesh file stc-drake cannot rewrite as OBJ; the message says why."""


class ScenarioNotice(UserWarning):
    """Something about a scenario worth saying that is not wrong (an empty file, a planner
    that assumes more grip than the contact plant's ground gives)."""


class ModelWarning(UserWarning):
    """Something in a robot model that Drake ignored or stc-drake left out."""


class UnstableStartWarning(UserWarning):
    """The scenario starts unstable, or too near an obstacle.

    It starts with the zero-moment point outside the support polygon, or nearer an
    obstacle than the safety distance.
    """


def scenario_error(error: Exception) -> ScenarioError:
    """`error` as a ScenarioError with the same message.

    Args:
        error: Any exception.

    Returns:
        `error` itself if it is a ScenarioError already, else a new ScenarioError with its message.
    """
    return error if isinstance(error, ScenarioError) else ScenarioError(str(error))


class WireWarning(UserWarning):
    """Something on the wire between the planner and a robot went wrong: a stale or malformed
    message, a lost stretch of them, a measured state that jumped. The run goes on, safely."""
