"""Drake's parser warnings about a robot model, gathered into one line.

A ROS robot description makes Drake's parser warn once per unsupported tag,
joint friction value or transmission: dozens of lines that say little. While
a model is parsed they are collected; afterwards one ModelWarning sums them
up by kind, and the full messages go to the `stc_drake.robots.model_files` logger at
DEBUG level.
"""

import contextlib
import logging
import re
import warnings
from collections import Counter

from stc_drake.errors import ModelWarning

LOGGER = logging.getLogger("stc_drake.robots.model_files")
KINDS = (  # (pattern in Drake's message, how the summary counts it)
    (re.compile(r"The tag '([^']+)'.*unsupported"), "unsupported tags"),
    (re.compile(r"'friction' attribute"), "joint friction values (Drake has no joint friction)"),
    (re.compile(r"<transmission> has a type"), "non-simple transmissions (their joints get no actuator)"),
    (re.compile(r"inertia", re.IGNORECASE), "physically invalid inertias"),
)
INVALID_INERTIAS = KINDS[3][1]
LINE = re.compile(r":(\d+): warning:")
LINK = re.compile(r"<link\s+name=\"([^\"]+)\"")


@contextlib.contextmanager
def collected_drake_warnings():
    """Within the block, Drake's log messages are kept in the yielded list, not printed.

    Yields:
        The list the messages go to, as text.
    """
    drake = logging.getLogger("drake")
    messages = []

    class Collector(logging.Handler):
        def emit(self, record):
            messages.append(record.getMessage())

    saved = drake.handlers[:], drake.propagate
    drake.handlers, drake.propagate = [Collector()], False
    try:
        yield messages
    finally:
        drake.handlers, drake.propagate = saved


def summary(model: str, messages: list[str], notes: list[str] = (), source: str = "") -> str | None:
    """One line on what Drake's parser said about `model`, and what stc-drake changed.

    Args:
        model: The model's URL or path, as the line names it.
        messages: Drake's parser messages.
        notes: The notes of what stc-drake changed.
        source: The model's text, to name the links the messages speak of.

    Returns:
        The line, or None when there is nothing to say.
    """
    counts, tags, links, other = Counter(), set(), [], 0
    for message in messages:
        for pattern, kind in KINDS:
            match = pattern.search(message)
            if match:
                counts[kind] += 1
                if match.groups():
                    tags.add(match.group(1))
                if kind == INVALID_INERTIAS:
                    links.append(_link_at(source, message))
                break
        else:
            other += 1
    details = {"unsupported tags": f" ({', '.join(sorted(tags))})",
               INVALID_INERTIAS: f" (of {', '.join(links)}: Drake put a tiny valid inertia in their place and kept "
                                 "their mass; correct their <inertia> to silence this)"}
    parts = [f"{n} {kind}" + details.get(kind, "") for kind, n in counts.items()]
    if other:
        parts.append(f"{other} other messages")
    said = ([f"Drake's parser warned of {', '.join(parts)}"] if parts else []) + list(notes)
    if not said:
        return None
    return (f"robot model '{model}': " + "; ".join(said)
            + " (each message: logging.getLogger('stc_drake.robots.model_files').setLevel(logging.DEBUG))")


def _link_at(source, message):
    """The name of the link whose element holds the line a Drake message points at, or '?'."""
    line = LINE.search(message)
    if not line:
        return "?"
    before = source.splitlines()[:int(line.group(1))]
    names = [LINK.search(text) for text in reversed(before)]
    return next((name.group(1) for name in names if name), "?")


def report(model: str, messages: list[str], notes: list[str] = (), source: str = "") -> None:
    """Logs every message at DEBUG level and warns once with their `summary`.

    Args:
        model: The model's URL or path.
        messages: Drake's parser messages.
        notes: The notes of what stc-drake changed, logged too.
        source: The parsed file's text.

    Warns:
        ModelWarning: With the summary, when there is anything to say.
    """
    for message in messages:
        LOGGER.debug("%s: %s", model, message)
    for note in notes:
        LOGGER.debug("%s: %s", model, note)
    line = summary(model, messages, notes, source)
    if line:
        warnings.warn(ModelWarning(line), stacklevel=3)
