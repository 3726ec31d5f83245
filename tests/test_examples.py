"""The scripts in examples/."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow  # each runs a whole example script

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def load_example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    return example


def test_composed_diagram_keeps_the_zmp_inside_and_the_robot_on_its_supports():
    margin, forces = load_example("compose_your_own_diagram").main()
    assert margin.size == 201 and forces.shape == (3, 201)
    assert np.all(margin > 0)
    assert np.all(forces > 10.0)  # N, every support loaded throughout


def test_paper_simulations_script(tmp_path, capsys):
    results = load_example("run_paper_simulations").main(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{name}.npz" for name in results)
    assert results["paper_sim1"].stability_twists.max() < 0 < results["paper_sim1_no_stc"].stability_twists.max()
    header = capsys.readouterr().out.splitlines()[0]
    assert all(name in header for name in results)


def test_obstacle_example_draws_both_runs_and_only_the_dampers_keep_clear(tmp_path, capsys):
    steered, unaware = load_example("steer_around_an_obstacle").main(tmp_path / "top.png")
    assert (tmp_path / "top.png").stat().st_size > 10_000
    assert steered.summary()["min_clearance"] > 0.029 and unaware.summary()["min_clearance"] < 0
    assert "least clearance" in capsys.readouterr().out


def test_pushes_example_prints_the_room_beside_the_exact_pivot_and_the_recovery_lowers_the_tilt(capsys):
    """One push, one heading: the room is never below the exact threshold and within one search
    step and a tenth of it; pushed, both runs do their task and the recovery's tilt is lower."""
    from stc_drake.planning.pivot import ROOM_SEARCH, ROOM_STEPS
    found, runs = load_example("pushes").main(headings=(45.0,), pushes=((15.0, 0.2),))
    (_, _, room, exact), = found
    assert exact <= room <= 1.1 * exact + ROOM_SEARCH / ROOM_STEPS
    off, on = runs[45.0]
    assert off.done() and on.done() and np.max(on.tilt) < np.max(off.tilt)
    assert "exact threshold" in capsys.readouterr().out
