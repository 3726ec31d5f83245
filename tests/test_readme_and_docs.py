"""The README stays short, and it and the pages under docs/ link only to what exists.

These read the Markdown sources only; building the site is `sphinx-build -W docs docs/_build`.
"""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs"
INDEX = DOCS / "index.md"
API = DOCS / "api.md"
MAX_README_LINES = 300

FENCE = re.compile(r"^(?P<fence>`{3,}|~{3,})(?P<info>[^\n]*)\n(?P<body>.*?)^(?P=fence)[ \t]*$", re.M | re.S)
INLINE_CODE = re.compile(r"(`+)(?:.+?)\1", re.S)
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+[\"'][^)]*[\"'])?\s*\)")
REFERENCE_DEFINITION = re.compile(r"^ {0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s|$)", re.M)
HTML_TARGET = re.compile(r"<(?:img|a|source)\b[^>]*?\b(?:src|href)\s*=\s*[\"']([^\"']+)[\"']", re.I)
HEADING = re.compile(r"^ {0,3}#{1,6}[ \t]+(.+?)[ \t#]*$", re.M)
SCHEME = re.compile(r"^[a-z][a-z0-9+.-]*:", re.I)


def pages():
    """Every Markdown page of the docs, not the build output or the extension."""
    return sorted(path for path in DOCS.rglob("*.md")
                  if not {"_build", "_ext"} & set(path.relative_to(DOCS).parts))


def markdown_files():
    return [README] + pages()


def without_code(text):
    """The text with code blocks and inline code blanked: a `[x](y)` there is no link."""
    text = FENCE.sub(lambda match: "\n" * match.group(0).count("\n"), text)
    return INLINE_CODE.sub("", text)


def link_targets(text):
    """The targets of every link and image in a Markdown text, outside code."""
    prose = without_code(text)
    return ([match.group(1) for match in LINK.finditer(prose)]
            + REFERENCE_DEFINITION.findall(prose) + HTML_TARGET.findall(prose))


def directives(text, name):
    """(argument, body) of every MyST ```{name} ... ``` block."""
    return [(match.group("info").strip()[len(name) + 2:].strip(), match.group("body"))
            for match in FENCE.finditer(text) if match.group("info").strip().startswith("{" + name + "}")]


def slug(heading):
    """A heading's anchor, as GitHub and MyST (`myst_heading_anchors`) make it."""
    heading = heading.replace("`", "").replace("*", "").strip().lower()
    return re.sub(r"[^\w\- ]", "", heading).replace(" ", "-")


def anchors(path):
    return {slug(heading) for heading in HEADING.findall(without_code(path.read_text(encoding="utf-8")))}


def relative(path):
    return path.relative_to(ROOT).as_posix()


def test_the_readme_is_short():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= MAX_README_LINES, (
        f"README.md has {len(lines)} lines, more than {MAX_README_LINES}: move the detail into a page under docs/")


@pytest.mark.parametrize("path", markdown_files(), ids=relative)
def test_every_relative_link_and_image_points_to_a_file(path):
    text = path.read_text(encoding="utf-8")
    targets = link_targets(text)
    targets += [argument for argument, _ in directives(text, "include")]
    targets += [argument for name in ("image", "figure") for argument, _ in directives(text, name)]
    broken = []
    for target in targets:
        if SCHEME.match(target) or target.startswith("/"):
            continue  # a web address, or a site-absolute path that Sphinx resolves
        file, _, anchor = target.partition("#")
        resolved = (path.parent / file).resolve() if file else path
        if not resolved.is_file():
            broken.append(f"{target}: no file {resolved}")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            broken.append(f"{target}: {relative(resolved)} has no heading with the anchor #{anchor}")
    assert not broken, f"{relative(path)}:\n" + "\n".join(broken)


def test_the_link_check_finds_broken_links():
    """The parser sees links and images, and only outside code."""
    text = ("See [a](docs/a.md#x), ![b](diagrams/b.png) and <img src='c.svg'>.\n"
            "[d]: e.yaml\n`[no](link)`\n```\n[no](link)\n```\n")
    assert link_targets(text) == ["docs/a.md#x", "diagrams/b.png", "e.yaml", "c.svg"]
    assert slug("Tip-over safety: what is `guaranteed`") == "tip-over-safety-what-is-guaranteed"


def toctree_entries():
    entries = []
    for _, body in directives(INDEX.read_text(encoding="utf-8"), "toctree"):
        for line in body.splitlines():
            line = line.strip()
            if line and not line.startswith(":"):
                # "Title <page>" names the page in angle brackets
                entries.append(re.sub(r"^.*<(.+)>$", r"\1", line).removesuffix(".md"))
    return entries


def test_every_docs_page_is_in_the_index_toctree():
    entries = toctree_entries()
    assert entries, "docs/index.md has no toctree"
    pages_but_index = {path.relative_to(DOCS).with_suffix("").as_posix() for path in pages()} - {"index"}
    assert sorted(pages_but_index - set(entries)) == [], "pages missing from the toctree of docs/index.md"
    assert sorted(set(entries) - pages_but_index) == [], "toctree entries without a page"
    assert len(entries) == len(set(entries)), "a page listed twice"


def test_the_readme_links_every_docs_page():
    linked = {(ROOT / target.partition("#")[0]).resolve()
              for target in link_targets(README.read_text(encoding="utf-8")) if not SCHEME.match(target)}
    missing = [relative(path) for path in pages() if path != INDEX and path.resolve() not in linked]
    assert not missing, f"README.md does not link these docs pages: {missing}"


def test_the_api_reference_documents_every_public_name():
    """docs/api.md has an autodoc directive for each name in `stc_drake.__all__`, and no other."""
    import stc_drake

    documented = re.findall(r"^\s*\.\. auto(?:class|function|exception|data|module)::\s*stc_drake\.(\w+)\s*$",
                            API.read_text(encoding="utf-8"), re.M)
    assert sorted(set(stc_drake.__all__) - set(documented)) == [], "public names missing from docs/api.md"
    assert sorted(set(documented) - set(stc_drake.__all__)) == [], "docs/api.md documents names not in __all__"
    assert len(documented) == len(set(documented)), "a name documented twice"
