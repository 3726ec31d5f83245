"""The figures the pages quote of runs, regenerated from the code and compared with the pages.

    python -m stc_drake.tools.doc_figures            # check every page: exit 1 if a figure drifted
    python -m stc_drake.tools.doc_figures --write    # rewrite the drifted figures in place
    python -m stc_drake.tools.doc_figures --list     # what each page quotes, and of which run
    python -m stc_drake.tools.doc_figures --nudge 1e-9   # which figures a last bit of round-off moves

The pages say what they quote of which run with HTML comments (`stc_drake.tools.doc_markers`),
and each figure is one of `stc_drake.tools.doc_metrics`. Each run is simulated once. A figure
matches when it is the code's value rounded as the page rounds it: one given to 0.1 within 0.05
of it, a count exactly; a bound is the least or the largest value of its runs, rounded so. The
runs are seeded and deterministic, so nothing else is allowed but where a marker says `±`.
"""

import argparse
import math
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache, partial
from pathlib import Path

from stc_drake.tools import doc_metrics
from stc_drake.tools.doc_markers import (
    COUNT_WORDS,
    ROOT,
    SUMMARY_LINE,
    WORDS,
    Finding,
    Page,
    Quote,
    Run,
    read_pages,
)

ON_THE_SAME_VALUE = 1e-9  # relative: a value this near a rounding boundary counts as on it


# Comparing a quote with the code.

@dataclass
class Quoted:
    """A figure as the page writes it: its value and how it is written."""

    value: float | int | bool | None | str
    decimals: int = 0
    minus: str = "−"
    plus: bool = False
    commas: bool = False
    word: bool = False


def parse_figure(text: str) -> Quoted:
    """The value of one figure: a number, never, yes, no, or a count in words."""
    if text in COUNT_WORDS:
        return Quoted(COUNT_WORDS[text], word=True)
    if text in ("yes", "no"):
        return Quoted(text == "yes", word=True)
    if text == "never":
        return Quoted(None, word=True)
    sign = text[0] if text[0] in "+−-" else ""
    digits = text[len(sign):]
    number = digits.replace(",", "")
    value = float(number) if "." in number else int(number)
    return Quoted(-value if sign in "−-" and sign else value, len(number.partition(".")[2]),
                  minus=sign if sign in "−-" and sign else "−", plus=sign == "+", commas="," in digits)


def matches(quoted: Quoted, value, tolerance: float = 0.0) -> bool:
    """Whether the code's value, rounded as the page rounds it, is the figure (or within `tolerance` of it)."""
    if isinstance(value, bool) or value is None or isinstance(quoted.value, bool) or quoted.value is None:
        return type(value) is type(quoted.value) and value == quoted.value
    if isinstance(value, int):
        return value == quoted.value
    if not isinstance(quoted.value, (int, float)) or math.isnan(value):
        return False
    allowed = tolerance + 10.0 ** -quoted.decimals / 2 + ON_THE_SAME_VALUE * max(1.0, abs(value))
    return abs(value - quoted.value) <= allowed


def written(quoted: Quoted, value) -> str | None:
    """The code's value written as the page writes the figure, or None where it cannot be."""
    if value is None or isinstance(value, bool):
        return {None: "never", True: "yes", False: "no"}[value] if quoted.word or quoted.value is None else None
    if isinstance(quoted.value, bool) or quoted.value is None:
        return None
    if isinstance(value, int) and quoted.word:
        return WORDS[3 + value] if 0 <= value < len(WORDS) - 3 else str(value)
    digits = f"{abs(value):{',' if quoted.commas else ''}.{quoted.decimals}f}"
    if float(digits.replace(",", "")) == 0:
        return digits
    return (quoted.minus if value < 0 else "+" if quoted.plus else "") + digits


def compare(quote: Quote, value) -> Finding | None:
    """None if the quote is the code's value; else the finding, naming page, figure and both values."""
    pieces = [piece.strip() for piece in quote.text.split("/")]
    values = value if isinstance(value, list) else [value]
    if len(pieces) != len(values):
        return Finding(f"{quote.where()}: {quote.describes()}: the page quotes {len(pieces)} figures "
                       f"('{quote.text}'), the code gives {len(values)}: {values}", quote)
    quoted = [parse_figure(piece) for piece in pieces]
    if all(matches(figure, item, quote.tolerance) for figure, item in zip(quoted, values)):
        return None
    texts = [written(figure, item) for figure, item in zip(quoted, values)]
    replacement = None if None in texts else " / ".join(texts) if len(texts) > 1 else texts[0]
    shown = replacement if replacement is not None else _plain(value)
    return Finding(f"{quote.where()}: {quote.describes()}: the page says {quote.text}, the code gives {shown}"
                   f" ({_plain(value)})" + ("" if replacement is not None else ": edit it by hand"),
                   quote, replacement)


def _plain(value):
    if isinstance(value, list):
        return " / ".join(_plain(item) for item in value)
    return f"{value:.6g}" if isinstance(value, float) else "never" if value is None else str(value)


def compare_summary(quote: Quote, lines: list[str]) -> Finding | None:
    """A summary line of the page against the code's line of the same label."""
    label = quote.metric.removeprefix("summary: ")
    code = next((line for line in lines if SUMMARY_LINE.match(line) and SUMMARY_LINE.match(line).group("label")
                 == label), None)
    if code is None:
        return Finding(f"{quote.where()}: the summary of {quote.runs[0].label()} has no line '{label}'", quote)
    mine, theirs = SUMMARY_LINE.match(quote.text).group("value"), SUMMARY_LINE.match(code).group("value")
    if mine == theirs:
        return None
    return Finding(f"{quote.where()}: the summary of {quote.runs[0].label()}: the page says {label} {mine}, "
                   f"the code prints {theirs}", quote, code)


# Running.

@lru_cache(maxsize=None)
def run_result(run: Run, nudge: float = 0.0):
    """The SimulationResult of a run, simulated once per process (its warnings are no figures).

    Args:
        run: The run.
        nudge: Degrees to turn the start's heading by: 1e-9 changes the first command in about
            its last bit, as another machine's round-off might.
    """
    from stc_drake.config.loading import load_scenario
    from stc_drake.simulation.run import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scenario = load_scenario(run.scenario, overrides=list(run.overrides))
        scenario.initial_heading_deg += nudge
        if run.contact:
            scenario.simulation.mode = "contact"
        return simulate(scenario)


@lru_cache(maxsize=None)
def summary_lines(run: Run, simulate_run: Callable = run_result) -> list[str]:
    """The lines `stc-drake simulate` prints as the run's summary."""
    from stc_drake.config.loading import load_scenario
    from stc_drake.robots.model_files import load_robot
    from stc_drake.tools.report import format_summary

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(load_scenario(run.scenario, overrides=list(run.overrides)))
    return format_summary(simulate_run(run), robot).splitlines()


def check(pages: list[Page], simulate_run: Callable = run_result, progress=None) -> list[Finding]:
    """Every quote of the pages against the code: the findings, the pages' unread markers first.

    Args:
        pages: The pages, read by `read_page`.
        simulate_run: Gives a Run's SimulationResult (default: `run_result`, each run once).
        progress: A stream to tell of each run and its time on, or None.
    """
    findings = [problem for page in pages for problem in page.problems]
    seen = set()
    for quote in (quote for page in pages for quote in page.quotes):
        for run in quote.runs:
            if run not in seen and progress is not None:
                began = time.perf_counter()
                simulate_run(run)
                print(f"ran {run.command()} in {time.perf_counter() - began:.1f} s", file=progress, flush=True)
            seen.add(run)
        try:
            finding = _check_quote(quote, simulate_run)
        except ValueError as error:
            finding = Finding(f"{quote.where()}: {quote.describes()}: {error}", quote)
        if finding is not None:
            findings.append(finding)
    return findings


def _check_quote(quote, simulate_run):
    if quote.metric.startswith("summary: "):
        return compare_summary(quote, summary_lines(quote.runs[0], simulate_run))
    values = [doc_metrics.metric_value(quote.metric, simulate_run(run)) for run in quote.runs]
    if quote.negated:
        values = [-value if isinstance(value, float) else value for value in values]
    if quote.bound is None:  # each run's value is the figure
        return next((finding for finding in (compare(replace(quote, runs=(run,)), value)
                                             for run, value in zip(quote.runs, values)) if finding), None)
    if any(not isinstance(value, (int, float)) or isinstance(value, bool) for value in values):
        raise ValueError("a bound over several runs is of a number")
    return compare(quote, min(values) if quote.bound == "≥" else max(values))


def rewrite(page: Page, findings: list[Finding]) -> tuple[str, list[Finding]]:
    """The page's text with each drifted figure replaced by the code's, and the findings it could not fix."""
    text, left = page.text, []
    ours = [finding for finding in findings if finding.quote is not None and finding.quote.page == page.path]
    for finding in sorted(ours, key=lambda finding: finding.quote.start, reverse=True):
        if finding.replacement is None:
            left.append(finding)
        else:
            text = text[:finding.quote.start] + finding.replacement + text[finding.quote.end:]
    return text, left


def main(argv: list[str] | None = None) -> int:
    """Checks (or with --write rewrites) the figures of the pages; 1 if one drifted or a marker is unread."""
    parser = argparse.ArgumentParser(prog="python -m stc_drake.tools.doc_figures", description=__doc__.split("\n")[0])
    parser.add_argument("pages", nargs="*", type=Path, help="the pages (default: README.md and docs/*.md)")
    parser.add_argument("--root", type=Path, default=ROOT, help="the repository the pages are of")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="compare, and exit 1 on a drifted figure (the default)")
    mode.add_argument("--write", action="store_true", help="rewrite the drifted figures in the pages")
    mode.add_argument("--list", action="store_true", help="list each quote and its run, without running")
    parser.add_argument("--nudge", type=float, default=0.0, metavar="DEG",
                        help="turn every run's start heading by this many degrees (1e-9: about a last bit), to see "
                             "which figures a round-off difference moves")
    args = parser.parse_args(argv)
    pages = read_pages(args.root, [path.resolve() for path in args.pages] or None)
    if args.list:
        for quote in (quote for page in pages for quote in page.quotes):
            print(f"{quote.where()}: {quote.text!r}: {quote.describes()}")
        for problem in (problem for page in pages for problem in page.problems):
            print(problem.message)
        return 1 if any(page.problems for page in pages) else 0
    simulate_run = partial(run_result, nudge=args.nudge) if args.nudge else run_result
    findings = check(pages, simulate_run, progress=sys.stderr)
    for finding in findings:
        print(finding.message)
    if args.write:
        left = [finding for finding in findings if finding.quote is None]
        for page in pages:
            text, unfixed = rewrite(page, findings)
            left += unfixed
            if text != page.text:
                (args.root / page.path).write_text(text, encoding="utf-8")
                print(f"rewrote {page.path}")
        return 1 if left else 0
    quotes = sum(len(page.quotes) for page in pages)
    print(f"{quotes - sum(finding.quote is not None for finding in findings)} of {quotes} figures match the code")
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
