"""Stability maps of a sweep table: the least margin over one or two varied parameters."""

import matplotlib.pyplot as plt
import numpy as np

from stc_drake.tools.plotting import DPI, save

UNSAFE_MARK = "x"


def draw_map(spec, rows, path) -> bool:
    """Draws the stability map of a sweep table into `path`.

    Min margin in mm; a run whose ZMP left the polygon, or that tipped on contact
    physics, is marked unsafe. Runs with an error are left out.

    Args:
        spec: The sweep spec.
        rows: The table's rows, as `read_table` gives them.
        path: The picture's file.

    Returns:
        Whether it drew: False (nothing drawn) when the spec varies more than two grid
        parameters or a value is no number.
    """
    good = [row for row in rows if not row["error"]]
    keys = spec.keys
    try:
        values = np.array([[float(row[key]) for key in keys] for row in good])
    except ValueError:
        return False
    if not good:
        return False
    margin = 1e3 * np.array([float(row["min_margin_m"]) for row in good])
    unsafe = (margin < 0) | np.array([row.get("tipped") == "true" for row in good])
    random = any(parameter.random for parameter in spec.parameters)
    figure, ax = plt.subplots(figsize=(8.0, 6.0), dpi=DPI, layout="constrained")
    if random:
        first, second = _most_telling(values, margin) if len(keys) > 1 else (0, None)
        x, y = values[:, first], values[:, second] if second is not None else margin
        drawn = ax.scatter(x, y, c=margin, cmap="RdYlGn", vmin=-np.max(np.abs(margin)), vmax=np.max(np.abs(margin)))
        ax.scatter(x[unsafe], y[unsafe], marker=UNSAFE_MARK, color="k", label="unsafe")
        ax.set(xlabel=keys[first], ylabel=keys[second] if second is not None else "min margin (mm)")
        figure.colorbar(drawn, ax=ax, label="min margin (mm)")
    elif len(keys) == 1:
        order = np.argsort(values[:, 0])
        ax.plot(values[order, 0], margin[order], "o-", label="min margin")
        ax.plot(values[unsafe, 0], margin[unsafe], UNSAFE_MARK, color="C3", ms=10, label="unsafe")
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set(xlabel=keys[0], ylabel="min margin (mm)")
    elif len(keys) == 2:
        xs, ys = np.unique(values[:, 0]), np.unique(values[:, 1])
        grid = np.full((ys.size, xs.size), np.nan)
        for (x, y), m in zip(values, margin):
            grid[np.searchsorted(ys, y), np.searchsorted(xs, x)] = m
        limit = np.nanmax(np.abs(grid))
        drawn = ax.pcolormesh(_edges(xs), _edges(ys), grid, cmap="RdYlGn", vmin=-limit, vmax=limit, shading="flat")
        ax.plot(values[unsafe, 0], values[unsafe, 1], UNSAFE_MARK, color="k", ms=8, label="unsafe")
        ax.set(xlabel=keys[0], ylabel=keys[1])
        figure.colorbar(drawn, ax=ax, label="min margin (mm)")
    else:
        plt.close(figure)
        return False
    if np.any(unsafe):
        ax.legend(loc="best", fontsize="small")
    ax.set_title(f"least stability margin over {len(good)} runs ({np.count_nonzero(unsafe)} unsafe)")
    save(figure, path)
    return True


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
