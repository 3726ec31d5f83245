"""The figures the pages quote of runs, regenerated from the code and compared with the pages.

    python -m stc_drake.tools.doc_figures            # check every page: exit 1 if a figure drifted
    python -m stc_drake.tools.doc_figures --write    # rewrite the drifted figures in place
    python -m stc_drake.tools.doc_figures --list     # what each page quotes, and of which run

A page marks what it quotes with HTML comments, which neither GitHub nor the site shows:

- `<!-- figures: RUN; RUN | COLUMN, COLUMN -->` on the line before a table: row i of the table
  is the i-th RUN, and each COLUMN says what its cells are: a metric of
  `stc_drake.tools.doc_metrics` (each cell's one figure, or its figures `a / b / c` for a
  metric of one value per support), `-` (no figure, or figures marked inside the cell), or
  options added to the row's run for the markers inside the cell (`--contact`).
- `<!-- figures: RUN | summary -->` on the line before a code block of `stc-drake simulate`'s
  summary: each of its lines must be the code's line of that label.
- `<!-- figures: RUN -->` anywhere in a paragraph: the run of the figure markers after it, to the
  end of the paragraph or the next such marker (`RUN; RUN`: several).
- `<!-- from: … -->` and any comment whose first word ends in a colon is a note, not a marker.
- `<!-- METRIC -->` just before a figure, `<!-- METRIC of RUN -->` for another run (`of --contact`:
  the scope's run with those options, `of A and B`: each of them), `<!-- ≥ METRIC -->` or
  `<!-- ≤ METRIC -->` for a bound ("at least", "within"): over several runs, the least or the
  largest of their values. `<!-- METRIC ±0.8 -->` allows that much more, in the figure's unit,
  for a run whose figure a last bit of round-off moves (`--nudge` shows which).

A RUN is what `stc-drake simulate RUN` takes: a scenario, `--contact`, `--set KEY=VALUE`. Each run
is simulated once. A figure matches when it is the code's value rounded as the page rounds it:
one given to 0.1 within 0.05 of it, a count exactly; a bound is the least or the largest value,
rounded so. The runs are seeded and deterministic, so nothing else is allowed.
"""

import argparse
import math
import re
import shlex
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import lru_cache, partial
from pathlib import Path

from stc_drake.tools import doc_metrics

ROOT = Path(__file__).resolve().parents[2]  # the repository whose pages these are
COMMENT = re.compile(r"<!--\s*(.*?)\s*-->", re.S)
FIGURES_MARKER = "figures:"
NUMBER = r"[+−-]?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?"
WORDS = ("never", "yes", "no", "none", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine",
         "ten", "eleven", "twelve")
COUNT_WORDS = {word: count for count, word in enumerate(WORDS[3:])}  # "none" is 0
WORD = r"(?:" + "|".join(WORDS) + r")\b"
FIGURE = rf"(?:{NUMBER}|{WORD})"
FIGURE_LIST = re.compile(rf"{FIGURE}(?:\s*/\s*{FIGURE})*")
NUMBERS = re.compile(NUMBER)
BOUNDS = ("≥", "≤")
ON_THE_SAME_VALUE = 1e-9  # relative: a value this near a rounding boundary counts as on it


@dataclass(frozen=True)
class Run:
    """A run as `stc-drake simulate` makes it: a scenario, contact mode or not, `--set` overrides."""

    scenario: str
    contact: bool = False
    overrides: tuple[str, ...] = ()

    def command(self) -> str:
        """The command line that runs it."""
        options = (["--contact"] if self.contact else []) + [f"--set {item}" for item in self.overrides]
        return " ".join(["stc-drake simulate", self.scenario, *options])

    def label(self) -> str:
        """The run as a marker names it."""
        return self.command().removeprefix("stc-drake simulate ")


def parse_run(text: str, base: Run | None = None) -> Run:
    """The Run of `SCENARIO [--contact] [--set KEY=VALUE]…` (optionally after `stc-drake simulate`),
    or of options alone added to `base`.

    Raises:
        ValueError: For text that names no run, or an unknown option.
    """
    words = shlex.split(text)
    if words[:2] == ["stc-drake", "simulate"]:
        words = words[2:]
    if words and not words[0].startswith("--"):
        run, words = Run(words[0]), words[1:]
    elif base is not None:
        run = base
    else:
        raise ValueError(f"'{text}' names no scenario")
    while words:
        option = words.pop(0)
        if option == "--contact":
            run = replace(run, contact=True)
        elif option == "--set" and words:
            run = replace(run, overrides=run.overrides + (words.pop(0),))
        else:
            raise ValueError(f"'{text}': a run takes --contact and --set KEY=VALUE, not '{option}'")
    return run


@dataclass
class Quote:
    """One figure a page quotes: where, what of which runs, and as what text."""

    page: str
    line: int
    start: int  # offsets of the figure's text in the page
    end: int
    text: str
    metric: str  # a doc_metrics name, or "summary: LABEL" for a line of a summary block
    runs: tuple[Run, ...]
    bound: str | None = None
    negated: bool = False  # the figure is the metric's negative: how far outside, for a margin
    tolerance: float = 0.0  # beyond the page's rounding, in the figure's unit: for a run that round-off moves

    def where(self) -> str:
        return f"{self.page}:{self.line}"

    def describes(self) -> str:
        runs = " and ".join(run.label() for run in self.runs)
        bound = f"{self.bound} " if self.bound else ""
        tolerance = f" ±{self.tolerance:g}" if self.tolerance else ""
        return f"{bound}{'−' if self.negated else ''}{self.metric}{tolerance} of {runs}"


@dataclass
class Finding:
    """A quote whose figure is not the code's, or a marker that cannot be read."""

    message: str
    quote: Quote | None = None
    replacement: str | None = None  # the text that --write puts in the quote's place


@dataclass
class Page:
    """A page's quotes and the markers on it that could not be read."""

    path: str
    text: str
    quotes: list[Quote] = field(default_factory=list)
    problems: list[Finding] = field(default_factory=list)


# Reading the markers.

def blocks(text: str) -> list[tuple[int, int]]:
    """(start, end) offsets of each block of a Markdown text: a fenced code block (with the lines
    just before it that are not blank), or lines up to a blank one."""
    spans, start, offset, fence = [], None, 0, None
    for line in text.splitlines(keepends=True):
        stripped = line.strip()
        if fence is not None:
            if stripped.startswith(fence):
                fence = None
        elif stripped.startswith(("```", "~~~")):
            fence = stripped[:3]
            start = offset if start is None else start
        elif not stripped:
            if start is not None:
                spans.append((start, offset))
            start = None
        elif start is None:
            start = offset
        offset += len(line)
    if start is not None:
        spans.append((start, offset))
    return spans


def read_page(path: str, text: str) -> Page:
    """The quotes that the markers on a page mark, and the markers that could not be read."""
    page = Page(path, text)
    for start, end in blocks(text):
        try:
            _read_block(page, start, end)
        except ValueError as error:
            page.problems.append(Finding(f"{path}:{line_of(text, start)}: {error}"))
    return page


def _read_block(page, start, end):
    """A block's quotes: its prose's, then those of the table or code block after a marker line."""
    offset = start
    for line in page.text[start:end].splitlines(keepends=True):
        marker = COMMENT.fullmatch(line.strip())
        if marker and marker.group(1).startswith(FIGURES_MARKER) and "|" in marker.group(1):
            _read_prose(page, start, offset, ())
            runs_text, _, spec = marker.group(1)[len(FIGURES_MARKER):].partition("|")
            runs = [parse_run(item) for item in runs_text.split(";") if item.strip()]
            if spec.strip() == "summary":
                _read_summary(page, offset + len(line), end, runs)
            else:
                _read_table(page, offset + len(line), end, runs, [item.strip() for item in spec.split(",")])
            return
        offset += len(line)
    _read_prose(page, start, end, ())


def line_of(text: str, offset: int) -> int:
    return text.count("\n", 0, offset) + 1


def _read_prose(page, start, end, runs):
    """The figure markers between start and end, each of `runs` or of the scope markers before it."""
    text = page.text
    code = _code_spans(text, start, end)
    for comment in COMMENT.finditer(text, start, end):
        if any(first <= comment.start() < last for first, last in code):
            continue  # a marker shown as code is no marker
        content = comment.group(1)
        if content.startswith(FIGURES_MARKER):
            runs = tuple(parse_run(item) for item in content[len(FIGURES_MARKER):].split(";") if item.strip())
        elif not _is_note(content) and (runs or _names_a_metric(content)):
            page.quotes.append(_figure_after(page, comment, runs, end))


CODE = re.compile(r"^[ \t]*(```|~~~).*?^[ \t]*\1|(`+).+?\2", re.S | re.M)


def _code_spans(text, start, end):
    """(start, end) of each code span and fenced code block between start and end."""
    return [match.span() for match in CODE.finditer(text, start, end)]


def _is_note(content):
    """Whether a comment is a note to the page's writers (`<!-- from: … -->`), not a marker."""
    words = content.split()
    return bool(words) and words[0].endswith(":")


def _names_a_metric(content):
    """Whether a comment outside a figures scope is a figure marker: it starts with a metric's name."""
    words = content.removeprefix("≥").removeprefix("≤").strip().lstrip("−-").split()
    return bool(words) and _is_metric(words[0])


def _is_metric(name):
    try:
        doc_metrics.split_metric(name)
    except ValueError:
        return False
    return True


def _figure_after(page, comment, runs, end) -> Quote:
    """The quote that the figure marker `comment` marks: the figure just after it."""
    content, where = comment.group(1), f"{page.path}:{line_of(page.text, comment.start())}"
    bound = next((sign for sign in BOUNDS if content.startswith(sign)), None)
    content = content.removeprefix(bound or "").strip()
    negated = content[:1] in ("−", "-")
    metric, _, of = content[1 if negated else 0:].partition(" of ")
    metric, _, tolerance = metric.strip().partition(" ±")
    doc_metrics.split_metric(metric)
    if of:
        base = runs[0] if len(runs) == 1 else None
        runs = tuple(parse_run(item, base) for item in of.split(" and "))
    if not runs:
        raise ValueError(f"{where}: the marker '{comment.group(0)}' has no run: put <!-- figures: RUN --> "
                         "before it, or name one with 'of RUN'")
    figure = FIGURE_LIST.match(page.text, _skip_spaces(page.text, comment.end()), end)
    if figure is None:
        raise ValueError(f"{where}: no figure just after '{comment.group(0)}'")
    return Quote(page.path, line_of(page.text, figure.start()), figure.start(), figure.end(), figure.group(0),
                 metric, runs, bound, negated, float(tolerance) if tolerance else 0.0)


def _skip_spaces(text, offset):
    while offset < len(text) and text[offset] in " \t":
        offset += 1
    return offset


def _read_table(page, start, end, runs, columns):
    rows = _table_rows(page.text, start, end)
    if len(rows) < 2:
        raise ValueError("a figures marker with columns stands before a table")
    header, body = rows[0], rows[2:]
    if len(columns) != len(header):
        raise ValueError(f"the marker names {len(columns)} columns, the table has {len(header)}")
    if len(runs) != len(body):
        raise ValueError(f"the marker names {len(runs)} runs, the table has {len(body)} rows")
    for run, cells in zip(runs, body):
        for column, (cell_start, cell_end) in zip(columns, cells):
            if column == "-" or column.startswith("--") or "<!--" in page.text[cell_start:cell_end]:
                cell_run = parse_run(column, run) if column.startswith("--") else run
                _read_prose(page, cell_start, cell_end, (cell_run,))
            else:
                page.quotes.append(_cell_figure(page, cell_start, cell_end, column, run))


def _table_rows(text, start, end):
    """Each row's cells as (start, end) offsets, between the pipes (a `\\|` is no pipe)."""
    rows, offset = [], start
    for line in text[start:end].splitlines(keepends=True):
        pipes = [offset + match.start() for match in re.finditer(r"(?<!\\)\|", line)]
        if line.strip().startswith("|") and len(pipes) >= 2:
            rows.append(list(zip([pipe + 1 for pipe in pipes[:-1]], pipes[1:])))
        offset += len(line)
    return rows


def _cell_figure(page, start, end, metric, run) -> Quote:
    """The one figure (or a / b / c) of a table cell whose column is a metric."""
    doc_metrics.split_metric(metric)
    cell = page.text[start:end]
    figures = [match for match in FIGURE_LIST.finditer(cell) if NUMBERS.search(match.group(0))]
    if not figures:
        figures = [match for match in FIGURE_LIST.finditer(cell) if match.group(0) == cell.strip()]
    where = f"{page.path}:{line_of(page.text, start)}"
    if len(figures) != 1:
        raise ValueError(f"{where}: the cell '{cell.strip()}' of column {metric} holds {len(figures)} figures, "
                         "not one: mark the others in it")
    match = figures[0]
    return Quote(page.path, line_of(page.text, start), start + match.start(), start + match.end(), match.group(0),
                 metric, (run,))


SUMMARY_LINE = re.compile(r"^(?P<label>\S.*?)\s{2,}(?P<value>\S+)(?:\s.*)?$")


def _read_summary(page, start, end, runs):
    if len(runs) != 1:
        raise ValueError("a summary block is of one run")
    text, offset, inside = page.text, start, False
    for line in text[start:end].splitlines(keepends=True):
        stripped = line.strip()
        if stripped.startswith(("```", "~~~")):
            inside = not inside
        elif inside and stripped:
            match = SUMMARY_LINE.match(line.rstrip("\n"))
            if match is None:
                raise ValueError(f"{page.path}:{line_of(text, offset)}: '{stripped}' is no summary line")
            page.quotes.append(Quote(page.path, line_of(text, offset), offset, offset + len(line.rstrip("\n")),
                                     line.rstrip("\n"), f"summary: {match.group('label')}", tuple(runs)))
        offset += len(line)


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


def page_paths(root: Path) -> list[Path]:
    """The README and every page under docs/ (not the build or the extension)."""
    docs = [path for path in sorted((root / "docs").rglob("*.md"))
            if not {"_build", "_ext"} & set(path.relative_to(root / "docs").parts)]
    return [root / "README.md"] + docs


def read_pages(root: Path = ROOT, paths: list[Path] | None = None) -> list[Page]:
    """The pages at `paths` (default: every page of the repository at `root`), read."""
    return [read_page(path.resolve().relative_to(root.resolve()).as_posix(), path.read_text(encoding="utf-8"))
            for path in (paths or page_paths(root))]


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
