"""The markers with which a page says what it quotes of which run, and the quotes they mark.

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
  largest of their values. `<!-- −METRIC -->` for its negative (how far outside, of a margin).
  `<!-- METRIC ±0.8 -->` allows that much more, in the figure's unit,
  for a run whose figure a last bit of round-off moves (`--nudge` shows which).

A RUN is what `stc-drake simulate RUN` takes: a scenario, `--contact`, `--set KEY=VALUE`.
"""

import re
import shlex
from dataclasses import dataclass, field, replace
from pathlib import Path

from stc_drake.tools import doc_metrics

ROOT = Path(__file__).resolve().parents[2]  # the repository whose pages these are
COMMENT = re.compile(r"<!--\s*(.*?)\s*-->", re.S)
CODE = re.compile(r"^[ \t]*(```|~~~).*?^[ \t]*\1|(`+).+?\2", re.S | re.M)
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
SUMMARY_LINE = re.compile(r"^(?P<label>\S.*?)\s{2,}(?P<value>\S+)(?:\s.*)?$")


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
            where = "" if str(error).startswith(f"{path}:") else f"{path}:{line_of(text, start)}: "
            page.problems.append(Finding(f"{where}{error}"))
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


def page_paths(root: Path) -> list[Path]:
    """The README and every page under docs/ (not the build or the extension)."""
    docs = [path for path in sorted((root / "docs").rglob("*.md"))
            if not {"_build", "_ext"} & set(path.relative_to(root / "docs").parts)]
    return [root / "README.md"] + docs


def read_pages(root: Path = ROOT, paths: list[Path] | None = None) -> list[Page]:
    """The pages at `paths` (default: every page of the repository at `root`), read."""
    return [read_page(path.resolve().relative_to(root.resolve()).as_posix(), path.read_text(encoding="utf-8"))
            for path in (paths or page_paths(root))]
