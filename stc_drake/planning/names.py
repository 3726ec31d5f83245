"""The names an entry point gives the systems it adds, so that several robots share one diagram."""


def system_prefix(name: str | None) -> str:
    """What an entry point prefixes to the names of the systems it adds: "NAME." for a robot's
    `name`, nothing for None (as Drake's helpers name a model instance's systems).

    Raises:
        ValueError: For a name that is not a non-empty text, or holds '/' (Drake's path separator).
    """
    if name is None:
        return ""
    if not isinstance(name, str) or not name or "/" in name:
        raise ValueError(f"name: a robot's name is a non-empty text without '/', not {name!r}")
    return name + "."
