"""The figures the pages quote of runs are the code's (`stc_drake.tools.doc_figures`, the markers
of `stc_drake.tools.doc_markers`).

`python -m stc_drake.tools.doc_figures` checks every marked figure of README.md and docs/; the
check here leaves out the contact runs given `--set` overrides (simulation 2 off the paper's
settings, about a minute and a half), which the command checks with the others. A run that a
test of the paper's scenarios has run already (`paper_run`) is not run again.
"""

from pathlib import Path

import numpy as np
import pytest

from stc_drake.config.loading import bundled_scenario_names
from stc_drake.simulation.run import SimulationResult
from stc_drake.tools import doc_figures, doc_markers
from stc_drake.tools.doc_figures import check, rewrite
from stc_drake.tools.doc_markers import Run, parse_run, read_page

ROOT = Path(__file__).resolve().parents[2]  # the checkout whose pages these are


def fake_result(margin_mm=(30.0, 20.0, 25.0), tracking_mm=0.5, forces=None):
    """A three-sample SimulationResult of the given margins (mm), tracking error (mm) and, for a
    contact run, normal forces (N, samples × supports)."""
    samples = len(margin_mm)
    zeros = np.zeros((samples, 3))
    desired = np.zeros((samples, 3))
    desired[:, 0] = 1e-3 * tracking_mm
    contact = {} if forces is None else {
        "normal_forces": np.asarray(forces, dtype=float), "tilt": np.radians([0.0, 0.05, 0.01]),
        "centre_of_pressure": np.zeros((samples, 2)), "wheel_slip": np.zeros((samples, 2)), "tipped": False}
    return SimulationResult(
        t=np.array([0.0, 0.5, 1.0]), configuration=np.zeros((samples, 6)), velocity_command=np.zeros((samples, 5)),
        acceleration=np.zeros((samples, 5)), stability_twists=-np.ones((samples, 3)),
        predicted_stability_twists=-np.ones((samples, 3)), zmp=np.zeros((samples, 2)),
        margin=1e-3 * np.asarray(margin_mm), replan=np.zeros(samples), end_effector_position=zeros,
        end_effector_desired_position=desired, status=np.zeros(samples, dtype=int), wheel_angles=np.zeros((samples, 2)),
        static_margin=np.full(samples, 0.05), periods_by_status=np.array([50, 0, 0, 0]), control_period=0.5, **contact)


FAKE_RUNS = {
    Run("fast"): fake_result(),
    Run("slow"): fake_result(margin_mm=(40.0, 45.0, 42.0), tracking_mm=1.27),
    Run("fast", contact=True): fake_result(forces=[[10.0, 5.0, 7.0], [0.2, 4.0, 6.0], [9.0, 5.5, 6.5]]),
}

FAKE_PAGE = """# A page

<!-- figures: fast; slow | -, min_margin, max_tracking_error -->
| run | min margin (mm) | tracking (mm) |
|---|---|---|
| fast | 20.0 | 0.50 |
| slow | 40.0 | 1.3 |

<!-- figures: fast --contact -->The robot stays up, but p1 lifts at <!-- first_lift[p1] -->0.5 s:
<!-- unloaded_supports -->one support goes to 0 N, and the tilt peaks at <!-- max_tilt -->0.05°; the
tipped: <!-- tipped -->no; kinematically <!-- min_margin of fast -->20 mm, at least
<!-- ≥ min_margin of fast and slow -->20 mm in both. A note <!-- from: somewhere --> is no figure,
and `<!-- figures: slow -->` and `<!-- min_margin -->` in code are shown, not read.
"""


def fake_check(text):
    page = read_page("fake.md", text)
    return page, check([page], FAKE_RUNS.__getitem__)


def test_a_page_whose_figures_are_the_code_s_passes():
    page, findings = fake_check(FAKE_PAGE)
    assert [finding.message for finding in findings] == []
    assert len(page.quotes) == 10
    assert {quote.metric for quote in page.quotes} >= {"first_lift[p1]", "unloaded_supports", "tipped"}


@pytest.mark.parametrize("drifted, message", [
    ("| fast | 20.0 | 0.50 |", "fake.md:6: min_margin of fast: the page says 20.2, the code gives 20.0"),
    ("peaks at <!-- max_tilt -->0.05°",
     "fake.md:10: max_tilt of fast --contact: the page says 0.07, the code gives 0.05"),
    ("<!-- unloaded_supports -->one", "fake.md:10: unloaded_supports of fast --contact: the page says two, "
                                      "the code gives one"),
    ("<!-- ≥ min_margin of fast and slow -->20", "fake.md:12: ≥ min_margin of fast and slow: the page says 21, "
                                                 "the code gives 20"),
])
def test_a_drifted_figure_fails_naming_the_page_the_figure_and_both_values(drifted, message):
    wrong = {"| fast | 20.0 | 0.50 |": "| fast | 20.2 | 0.50 |", "peaks at <!-- max_tilt -->0.05°":
             "peaks at <!-- max_tilt -->0.07°", "<!-- unloaded_supports -->one": "<!-- unloaded_supports -->two",
             "<!-- ≥ min_margin of fast and slow -->20": "<!-- ≥ min_margin of fast and slow -->21"}[drifted]
    page, findings = fake_check(FAKE_PAGE.replace(drifted, wrong))
    assert len(findings) == 1 and findings[0].message.startswith(message), findings[0].message
    text, left = rewrite(page, findings)
    assert text == FAKE_PAGE and left == []


def test_a_figure_matches_to_half_its_last_digit_and_a_count_exactly():
    """1.3 stands for 1.25 to 1.35, 40 for 39.5 to 40.5; 1.30 does not stand for 1.27."""
    _, findings = fake_check(FAKE_PAGE.replace("| slow | 40.0 | 1.3 |", "| slow | 40.0 | 1.30 |"))
    assert [finding.message.split(": ", 1)[1] for finding in findings] == [
        "max_tracking_error of slow: the page says 1.30, the code gives 1.27 (1.27)"]
    _, findings = fake_check(FAKE_PAGE.replace("| slow | 40.0 | 1.3 |", "| slow | 40 | 1.3 |"))
    assert findings == []
    assert doc_figures.written(doc_figures.parse_figure("−1,234"), -2345) == "−2,345"
    assert doc_figures.written(doc_figures.parse_figure("+0.8"), 0.84) == "+0.8"


def test_a_figure_of_several_runs_without_a_bound_is_each_one_s():
    _, findings = fake_check(FAKE_PAGE.replace("<!-- ≥ min_margin of fast and slow -->20 mm in both",
                                               "<!-- min_margin of fast and slow -->20 mm in both"))
    assert [finding.message for finding in findings] == [
        "fake.md:12: min_margin of slow: the page says 20, the code gives 40 (40)"]


@pytest.mark.parametrize("broken, complaint", [
    ("fast; slow | -, min_margin, max_tracking_error", "the marker names 2 runs, the table has 3 rows"),
    ("fast; slow | -, min_margin", "the marker names 2 columns, the table has 3"),
    ("fast; slow | -, margin, max_tracking_error", "unknown metric 'margin'"),
    ("fast; slow --fast | -, min_margin, max_tracking_error", "not '--fast'"),
])
def test_a_marker_that_cannot_be_read_fails_saying_why(broken, complaint):
    text = FAKE_PAGE.replace("fast; slow | -, min_margin, max_tracking_error", broken)
    if "2 runs" in complaint:
        text = text.replace("| slow | 40.0 | 1.3 |", "| slow | 40.0 | 1.3 |\n| fast | 20.0 | 0.50 |")
    _, findings = fake_check(text)
    assert any(complaint in finding.message for finding in findings), [finding.message for finding in findings]


def test_a_run_is_what_stc_drake_simulate_takes():
    assert parse_run("stc-drake simulate paper_sim2 --contact --set path.duration=2.0") == Run(
        "paper_sim2", True, ("path.duration=2.0",))
    assert parse_run("--contact", Run("push_force")).command() == "stc-drake simulate push_force --contact"


def test_every_marked_run_is_a_bundled_scenario_and_every_page_s_marks_read():
    pages = doc_markers.read_pages(ROOT)
    assert [problem.message for page in pages for problem in page.problems] == []
    quotes = [quote for page in pages for quote in page.quotes]
    assert len(quotes) > 200  # the README's tables and summary, and docs/'s
    names = set(bundled_scenario_names())
    assert {run.scenario.partition(":")[0] for quote in quotes for run in quote.runs} <= names


def in_ci(run):
    """The runs this test checks: kinematic ones, and contact ones of a bundled scenario as it stands."""
    return not (run.contact and run.overrides)


@pytest.fixture(scope="module")
def page_findings(paper_run):
    """A page's findings, of the figures of the runs `in_ci`; each run is simulated once."""
    def simulate_run(run):
        if not run.overrides and ":" not in run.scenario:
            return paper_run(run.scenario, run.contact)  # shared with the paper scenarios' tests
        return doc_figures.run_result(run)

    def findings(path):
        page = doc_markers.read_pages(ROOT, [ROOT / path])[0]
        page.quotes = [quote for quote in page.quotes if all(in_ci(run) for run in quote.runs)]
        return check([page], simulate_run)
    return findings


@pytest.mark.slow
@pytest.mark.parametrize("page", [path.relative_to(ROOT).as_posix() for path in doc_markers.page_paths(ROOT)])
def test_the_page_s_figures_are_what_the_code_gives(page_findings, page):
    messages = [finding.message for finding in page_findings(page)]
    assert not messages, ("figures drifted; `python -m stc_drake.tools.doc_figures --write` rewrites them:\n"
                          + "\n".join(messages))
