"""What a stop names as the rows that kept the robot from moving on (`stc_qp.unmet_families`):
a block whose ground forces have a free split misses exactly where no split meets it."""

import numpy as np

from stc_drake.config.loading import load_scenario
from stc_drake.planning.ground_forces import block_shortfall
from stc_drake.planning.qp import BINDING_TOLERANCE, RowBlock
from stc_drake.planning.rows import Phase
from stc_drake.planning.stc_qp import StcQp, unmet_families
from stc_drake.robots.model_files import load_robot


def test_a_block_with_a_split_misses_where_no_split_meets_it_as_the_lp_says():
    """Random stops of the payload carrier with the ground's rows: the rows named, against the
    least largest miss over every split (an LP, `block_shortfall`), block by block."""
    scenario = load_scenario("carry_payload", overrides=["controller.uncertainty={payload_mass: 1.5, mass_scale: 0.1}"])
    robot = load_robot(scenario)
    qp = StcQp(robot, scenario.controller, 10.0)
    q = scenario.initial_configuration(robot)
    rng = np.random.default_rng(7)
    outcomes = []
    for _ in range(12):
        lin = qp.linearisation(q, rng.uniform(-1.0, 1.0, 5) * np.array([2.0, 2.0, 0.3, 0.3, 0.3]))
        command, _ = qp.stop(lin)
        for block in qp.blocks(lin, Phase.MOVING):
            if block.own_variables:
                named = unmet_families([block], command)
                shortfall = block_shortfall(block._replace(bound=block.bound - block.matrix @ command))
                assert bool(named) == (shortfall > BINDING_TOLERANCE) and named <= set(block.families())
                outcomes.append(bool(named))
    assert any(outcomes) and not all(outcomes)  # both cases were seen


def test_the_rows_named_are_the_two_that_cross_and_one_that_fails_alone():
    """w ≤ 1 (row 0), −w ≤ −3 (w ≥ 3, row 1), 0·w ≤ −1 (row 2), w ≤ 5 (row 3): rows 0 and 1 cross,
    row 2 fails alone, row 3 is met by any w ≤ 5."""
    block = RowBlock(np.zeros((4, 1)), np.array([1.0, -3.0, -1.0, 5.0]), auxiliary=np.array([[1.0], [-1.0], [0.0],
                                                                                              [1.0]]),
                     family=("a", "b", "c", "d"))
    assert unmet_families([block], np.zeros(1)) == {"a", "b", "c"}
    met = block._replace(bound=np.array([4.0, -3.0, 1.0, 5.0]))  # 3 ≤ w ≤ 4
    assert unmet_families([met], np.zeros(1)) == frozenset()


def test_at_the_tolerance_a_split_misses_as_the_lp_says_whatever_the_coefficients():
    """w ≤ 0 with −10·w ≤ −9e-5 (w ≥ 9e-6): the best w misses both by 8.2e-6 in the rows' units,
    under the 1e-5 tolerance, though the second misses by 9e-5 at w = 0; with twice the room's
    gap the pair misses by 1.6e-5, over it."""
    for gap, named in ((9e-5, frozenset()), (1.8e-4, {"u", "l"})):
        block = RowBlock(np.zeros((2, 1)), np.array([0.0, -gap]), auxiliary=np.array([[1.0], [-10.0]]),
                         family=("u", "l"))
        assert unmet_families([block], np.zeros(1)) == named
        assert (block_shortfall(block) > BINDING_TOLERANCE) == bool(named)
