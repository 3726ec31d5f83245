"""The sweep's map draws against the varied keys that are numbers, and says what it leaves out."""

import matplotlib.image
import numpy as np
import pytest

from stc_drake.tools.sweep_map import draw_map, least_grid, map_axes
from stc_drake.tools.sweep_spec import parse_spec


def _rows(keys, count, seed=0, **fixed):
    """`count` finished runs, each key a random number unless `fixed` gives its texts, every
    third run with its ZMP 4 mm outside (m)."""
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(count):
        row = {key: fixed[key][i % len(fixed[key])] if key in fixed else repr(float(rng.uniform(0.0, 2.0)))
               for key in keys}
        rows.append({**row, "min_margin_m": repr(-0.004 if i % 3 == 0 else 0.01 + 0.001 * i), "tipped": "",
                     "error": ""})
    return rows


def test_one_grid_key_and_random_ones_with_a_mode_held_draw_against_the_numbers(tmp_path):
    """A fault soak's shape: a seed on the grid, the mode held at 'contact', the rest drawn."""
    spec = parse_spec({"scenario": "paper_sim2", "samples": 1, "seed": 0, "parameters": [
        {"key": "simulation.seed", "linspace": [0, 9, 10]}, {"key": "simulation.mode", "values": ["contact"]},
        {"key": "payload.mass", "uniform": [0.0, 2.0]}, {"key": "path.duration", "uniform": [1.0, 2.0]}]})
    rows = _rows(spec.keys, 10, **{"simulation.seed": [f"{i}.0" for i in range(10)], "simulation.mode": ["contact"]})
    assert map_axes(spec.keys, rows) == (["simulation.seed", "payload.mass", "path.duration"], [])
    outcome = draw_map(spec, rows, tmp_path / "map.png")
    assert outcome.drawn and outcome.notes == ()
    assert matplotlib.image.imread(tmp_path / "map.png").shape[:2] == (600, 800)


def test_one_grid_key_and_variants_draw_every_run_against_it_and_say_what_is_left_out(tmp_path):
    spec = parse_spec({"scenario": "paper_sim2", "parameters": [{"key": "path.duration", "values": [1.0, 2.0, 3.0]}],
                       "variants": {"stc": {}, "no_stc": {"controller.enforce_stc": False}}})
    rows = _rows(spec.keys, 6, **{"path.duration": ["1.0", "1.0", "2.0", "2.0", "3.0", "3.0"],
                                  "variant": ["stc", "no_stc"]})
    assert map_axes(spec.keys, rows) == (["path.duration"], ["variant"])
    outcome = draw_map(spec, rows, tmp_path / "map.png")
    assert outcome.drawn and outcome.notes == (
        "map.png leaves out variant, whose values are no numbers: it draws their runs together",)
    assert (tmp_path / "map.png").stat().st_size > 10_000


@pytest.mark.parametrize("fixed, note", [
    ({"simulation.mode": ["contact", "kinematic"]}, "no map.png: no varied key's values are numbers"),
    ({"simulation.mode": ["contact"]}, "no map.png: no key takes more than one value"),
])
def test_a_map_with_nothing_to_draw_against_says_why(tmp_path, fixed, note):
    spec = parse_spec({"scenario": "paper_sim2", "parameters": [
        {"key": "simulation.mode", "values": sorted(set(fixed["simulation.mode"]))}]})
    outcome = draw_map(spec, _rows(spec.keys, 4, **fixed), tmp_path / "map.png")
    assert not outcome.drawn and outcome.notes == (note,) and not (tmp_path / "map.png").exists()


def test_a_heatmap_cell_holds_the_least_margin_of_its_runs(tmp_path):
    """Two grid keys and a variant left out: each cell the worse of its two runs."""
    spec = parse_spec({"scenario": "paper_sim2", "parameters": [
        {"key": "path.duration", "values": [1.0, 2.0]}, {"key": "payload.mass", "values": [0.0, 1.0]}],
        "variants": {"a": {}, "b": {}}})
    rows = _rows(spec.keys, 8, **{"path.duration": ["1.0", "1.0", "2.0", "2.0"],
                                  "payload.mass": ["0.0", "0.0", "0.0", "0.0", "1.0", "1.0", "1.0", "1.0"],
                                  "variant": ["a", "b"]})
    assert draw_map(spec, rows, tmp_path / "map.png").drawn
    values = np.array([[float(row["path.duration"]), float(row["payload.mass"])] for row in rows])
    xs, ys, grid = least_grid(values, np.array([1e3 * float(row["min_margin_m"]) for row in rows]))
    assert xs.tolist() == [1.0, 2.0] and ys.tolist() == [0.0, 1.0]
    np.testing.assert_allclose(grid, [[-4.0, -4.0], [14.0, -4.0]])  # runs 0, 1 | 2, 3 over 4, 5 | 6, 7
