"""Scratch values kept per context: a plant context to evaluate the dynamics in, the
programs a controller solves, memoised shape facts.

Each is a cache entry that depends on nothing, so Drake allocates one per system context
(as its C++ differential-IK integrator keeps its robot context) and never recomputes it;
the system overwrites what it needs before each use.
"""

from collections.abc import Callable

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem, ValueProducer


class Scratch:
    """One scratch value per context of `system`, made by `allocate()`.

    Args:
        system: The system whose contexts each get a value; it declares the cache entry.
        name: The cache entry's name.
        allocate: Makes a fresh value.
    """

    def __init__(self, system: LeafSystem, name: str, allocate: Callable[[], object]):
        self._entry = system.DeclareCacheEntry(
            name, ValueProducer(allocate=lambda: AbstractValue.Make(allocate()), calc=lambda context, value: None),
            {system.nothing_ticket()})

    def get(self, context: Context):
        """The scratch value of the system context `context`.

        Args:
            context: A context of the system.

        Returns:
            The value, mutable: the caller overwrites what it needs.
        """
        return self._entry.get_mutable_cache_entry_value(context).GetMutableValueOrThrow()
