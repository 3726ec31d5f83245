"""The row families of a control period's programs: one module per family, one interface.

A planner's period is a *recipe*: a list of row families, each of which gives its rows for a
period through one call, `blocks(linearisation, phase)`, as Drake's
DifferentialInverseKinematicsSystem builds its program from ingredients and pink's `limits`
give theirs. The phase says which program asks:

- `Phase.MOVING`: the main and the relaxed programs, whose command must leave the robot
  safe over this period and along the brake after it;
- `Phase.STOPPING`: the stops, which hold the rows at this period's start.

Each family owns its points of the period, its slack price and its name. A family that is
`essential` is kept by the plain stop (the stop that follows where no braking command meets
every family's stopping rows), which lets it give way at its `stop_slack` where it has one; the
stop of least tipping, after it, minimises the largest of the stopping rows of the family that
is `least_tipping` (the ZMP's), the other essential families' rows as the plain stop holds
them. A planner variant is another list of families (`stc_drake.planning.recipe`).
"""

import enum

from stc_drake.planning.qp import JOINT_LIMITS, RowBlock, SlackPrice


class Phase(enum.Enum):
    """Which programs a family's rows are for (module docstring)."""

    MOVING = "moving"
    STOPPING = "stopping"


class RowFamily:
    """A family of rows (module docstring); a subclass sets its names and gives `blocks`.

    Attributes:
        name: What the family is called.
        binding_names: The names its rows bind under (one family may have rows of several: the
            ground's floor, traction and wheel torques).
        essential: Kept by the plain stop.
        stop_slack: The SlackPrice at which the plain stop lets an essential family give way;
            None: it holds.
        least_tipping: Its stopping rows are the twists the stop of least tipping minimises.
    """

    name: str = ""
    binding_names: tuple = ()
    essential: bool = False
    stop_slack: SlackPrice | None = None
    least_tipping: bool = False

    def blocks(self, linearisation, phase: Phase) -> list[RowBlock]:
        """The family's rows for one period.

        Args:
            linearisation: The Linearisation of the period.
            phase: Which programs ask (Phase).

        Returns:
            The RowBlocks (none where the family has no rows this period).
        """
        raise NotImplementedError


def binding_names(recipe) -> tuple:
    """The names a recipe's rows bind under, in recipe order, then JOINT_LIMITS (the joint box)."""
    names = [name for family in recipe for name in family.binding_names]
    return tuple(dict.fromkeys(names + [JOINT_LIMITS]))
