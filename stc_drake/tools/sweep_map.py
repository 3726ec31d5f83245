"""Stability maps of a sweep table: the least margin over the varied parameters.

A map draws against the keys whose values vary and are numbers: a line over one grid
parameter, a heatmap over two, and otherwise the least margin against the one key it has, or
a scatter over the two keys whose values explain most of its spread. A key held at one value
says nothing and is left out; a varied key whose values are no numbers (a variant, a mode) is
left out with a note, its runs drawn together.
"""

from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np

from stc_drake.tools.plotting import DPI, save

UNSAFE_MARK = "x"
SAFE_COLOUR, UNSAFE_COLOUR = "C2", "C3"


@dataclass(frozen=True)
class MapOutcome:
    """What `draw_map` did.

    Attributes:
        drawn: Whether it wrote the picture.
        notes: Why it drew nothing, or what it left out: a sentence each.
    """

    drawn: bool
    notes: tuple[str, ...] = ()


def draw_map(spec, rows, path) -> MapOutcome:
    """Draws the stability map of a sweep table into `path`.

    Min margin in mm; a run whose ZMP left the polygon, or that tipped on contact
    physics, is marked unsafe. Runs with an error are left out.

    Args:
        spec: The sweep spec.
        rows: The table's rows, as `read_table` gives them.
        path: The picture's file.

    Returns:
        A MapOutcome: nothing drawn when no run finished, or no varied key's values are numbers.
    """
    good = [row for row in rows if not row["error"]]
    if not good:
        return MapOutcome(False, (f"no {path.name}: no run finished without an error",))
    axes, left_out = map_axes(spec.keys, good)
    notes = (f"{path.name} leaves out {', '.join(left_out)}, whose values are no numbers: it draws "
             "their runs together",) if left_out else ()
    if not axes:
        why = "no varied key's values are numbers" if left_out else "no key takes more than one value"
        return MapOutcome(False, (f"no {path.name}: {why}",))
    values = np.array([[float(row[key]) for key in axes] for row in good])
    margin = 1e3 * np.array([float(row["min_margin_m"]) for row in good])
    unsafe = (margin < 0) | np.array([row.get("tipped") == "true" for row in good])
    random = {parameter.key for parameter in spec.parameters if parameter.random}
    alone = not left_out and not random.intersection(axes)  # each grid point one run
    figure, ax = plt.subplots(figsize=(8.0, 6.0), dpi=DPI, layout="constrained")
    if len(axes) == 1 and alone:
        _line(ax, axes[0], values[:, 0], margin, unsafe)
    elif len(axes) == 1:
        _outcomes(ax, axes[0], values[:, 0], margin, unsafe)
    elif len(axes) == 2 and not random.intersection(axes):
        _heatmap(figure, ax, axes, values, margin, unsafe)
    else:
        _scatter(figure, ax, axes, values, margin, unsafe)
    if np.any(unsafe) or (len(axes) == 1 and not alone):
        ax.legend(loc="best", fontsize="small")
    ax.set_title(f"least stability margin over {len(good)} runs ({np.count_nonzero(unsafe)} unsafe)")
    save(figure, path)
    return MapOutcome(True, notes)


def map_axes(keys, rows) -> tuple[list[str], list[str]]:
    """The keys a map can draw against, and the varied keys it leaves out.

    Args:
        keys: The sweep's varied keys (`SweepSpec.keys`).
        rows: The rows to draw.

    Returns:
        (the keys taking more than one value, all numbers; those taking more than one value,
        not all numbers), each in the spec's order. A key held at one value is in neither.
    """
    axes, left_out = [], []
    for key in keys:
        texts = {row[key] for row in rows}
        if len(texts) < 2:
            continue
        (axes if all(_is_number(text) for text in texts) else left_out).append(key)
    return axes, left_out


def _is_number(text):
    try:
        float(text)
    except (TypeError, ValueError):
        return False
    return True


def _line(ax, key, x, margin, unsafe):
    """The least margin over one grid parameter, a run per value."""
    order = np.argsort(x)
    ax.plot(x[order], margin[order], "o-", label="min margin")
    ax.plot(x[unsafe], margin[unsafe], UNSAFE_MARK, color=UNSAFE_COLOUR, ms=10, label="unsafe")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set(xlabel=key, ylabel="min margin (mm)")


def _outcomes(ax, key, x, margin, unsafe):
    """Every run's least margin against one key, coloured by its outcome: the runs at one value
    differ in what else is drawn or left out."""
    ax.scatter(x[~unsafe], margin[~unsafe], color=SAFE_COLOUR, label="safe")
    if np.any(unsafe):
        ax.scatter(x[unsafe], margin[unsafe], marker=UNSAFE_MARK, color=UNSAFE_COLOUR, label="unsafe")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set(xlabel=key, ylabel="min margin (mm)")


def least_grid(values, margin):
    """The least margin in each cell of two grid parameters.

    Args:
        values: (n, 2) the runs' values of the two keys.
        margin: (n,) their least margins.

    Returns:
        (the first key's values, sorted; the second's; grid[j, i] the least margin of the runs
        at (xs[i], ys[j]), nan where there is none).
    """
    xs, ys = np.unique(values[:, 0]), np.unique(values[:, 1])
    grid = np.full((ys.size, xs.size), np.nan)
    for (x, y), m in zip(values, margin):
        cell = np.searchsorted(ys, y), np.searchsorted(xs, x)
        grid[cell] = np.fmin(grid[cell], m)
    return xs, ys, grid


def _heatmap(figure, ax, keys, values, margin, unsafe):
    """The least margin over two grid parameters: each cell the least of its runs."""
    xs, ys, grid = least_grid(values, margin)
    limit = np.nanmax(np.abs(grid))
    drawn = ax.pcolormesh(_edges(xs), _edges(ys), grid, cmap="RdYlGn", vmin=-limit, vmax=limit, shading="flat")
    ax.plot(values[unsafe, 0], values[unsafe, 1], UNSAFE_MARK, color="k", ms=8, label="unsafe")
    ax.set(xlabel=keys[0], ylabel=keys[1])
    figure.colorbar(drawn, ax=ax, label="min margin (mm)")


def _scatter(figure, ax, keys, values, margin, unsafe):
    """Every run at its values of the two keys that explain most of the margin's spread,
    coloured by its margin, the least drawn last."""
    first, second = _most_telling(values, margin)
    order = np.argsort(margin)[::-1]
    x, y, margin, unsafe = values[order, first], values[order, second], margin[order], unsafe[order]
    limit = np.max(np.abs(margin))
    drawn = ax.scatter(x, y, c=margin, cmap="RdYlGn", vmin=-limit, vmax=limit)
    ax.scatter(x[unsafe], y[unsafe], marker=UNSAFE_MARK, color="k", label="unsafe")
    ax.set(xlabel=keys[first], ylabel=keys[second])
    figure.colorbar(drawn, ax=ax, label="min margin (mm)")


def _most_telling(values, margin):
    """The two columns whose values explain most of the margin's spread (R² of a line each)."""
    scores = []
    for column in values.T:
        if np.ptp(column) == 0:
            scores.append(0.0)
            continue
        scores.append(np.corrcoef(column, margin)[0, 1] ** 2 if np.ptp(margin) > 0 else 0.0)
    first, second = np.argsort(scores)[::-1][:2]
    return int(first), int(second)


def _edges(centres):
    """Cell edges around sorted cell centres."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    middles = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - middles[0]], middles, [2 * centres[-1] - middles[-1]]])
