"""Every relative link of README.md and docs/*.md points at a file of the repository, so
that the pages work where they are read without a build (on GitHub); anchors are not
checked."""

from __future__ import annotations

import re
from pathlib import Path
from urllib.parse import unquote

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

FENCE = re.compile(r"^ {0,3}(```|~~~).*?^ {0,3}\1[^\n]*$", re.S | re.M)
CODE_SPAN = re.compile(r"(`+)(?!`).*?(?<!`)\1(?!`)", re.S)
COMMENT = re.compile(r"<!--.*?-->", re.S)
#: ``[text](target)`` and ``![alt](target)``, the text on several lines or with brackets in it.
INLINE = re.compile(r"\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*(<[^>]*>|[^)\s]+)(?:\s+(?:\"[^\"]*\"|'[^']*'|\([^)]*\)))?\s*\)")
#: ``[label]: target`` (a link reference definition).
REFERENCE = re.compile(r"^ {0,3}\[[^\]]+\]:\s*(<[^>]*>|\S+)", re.M)
#: ``<a href="...">``, ``<img src="...">``.
HTML = re.compile(r"<(?:a|img)\b[^>]*?\b(?:href|src)\s*=\s*[\"']([^\"']*)[\"']", re.I)
SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def links(text: str) -> list[str]:
    """The link targets of a Markdown page, outside code blocks, code spans and comments."""
    text = COMMENT.sub("", FENCE.sub("", text))
    text = CODE_SPAN.sub("", text)
    found = [m.group(1) for pattern in (INLINE, REFERENCE, HTML) for m in pattern.finditer(text)]
    return [t[1:-1] if t.startswith("<") and t.endswith(">") else t for t in found]


def missing_targets(page: Path) -> tuple[int, list[str]]:
    """How many relative links ``page`` has, and those whose file does not exist."""
    relative, missing = 0, []
    for target in links(page.read_text()):
        if SCHEME.match(target) or target.startswith(("//", "#")):
            continue  # a URL, an e-mail address, or an anchor of the page itself
        relative += 1
        path = unquote(re.split(r"[#?]", target, maxsplit=1)[0])
        resolved = ROOT / path.lstrip("/") if path.startswith("/") else page.parent / path
        if not resolved.exists():
            missing.append(target)
    return relative, missing


@pytest.mark.parametrize("page", [pytest.param(p, id=str(p.relative_to(ROOT))) for p in PAGES])
def test_every_relative_link_points_at_a_file(page):
    _, missing = missing_targets(page)
    assert missing == [], f"{page.relative_to(ROOT)} links to files that do not exist: {missing}"


def test_the_pages_have_links_to_check():
    counts = {p.name: missing_targets(p)[0] for p in PAGES}
    assert sum(counts.values()) > 20, counts
    assert counts["index.md"] >= 9  # the table of pages


def test_the_check_sees_a_dead_link(tmp_path):
    (tmp_path / "there.md").write_text("# there\n")
    page = tmp_path / "page.md"
    page.write_text(
        "See [the page](there.md#there), [a page\non two lines](there.md), ![a figure](figure.png),\n"
        "[a site](https://example.org/x.md), [an anchor](#here), `[code](code.md)` and [a dead link](gone.md \"title\").\n\n"
        "```markdown\n[in a block](block.md)\n```\n\n<!-- [in a comment](comment.md) -->\n"
        '[ref]: <other dir/gone.md>\n<a href="nowhere.md">html</a>\n'
    )
    relative, missing = missing_targets(page)
    assert missing == ["figure.png", "gone.md", "other dir/gone.md", "nowhere.md"]
    assert relative == 6
