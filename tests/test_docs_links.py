"""
Every relative link in the README and the docs pages leads somewhere.

A link names a file of the repository, and its anchor, if any, a heading of that file, as
GitHub derives heading anchors. Links in code (fenced blocks, inline spans) are text, not
links, and web addresses are not followed.
"""
from pathlib import Path
import re

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "NOTATION.md", *sorted((ROOT / "docs").glob("*.md"))]

FENCE = re.compile(r"^(```|~~~).*?^\1[^\n]*$", re.MULTILINE | re.DOTALL)
INDENTED_CODE = re.compile(r"^(?: {4}|\t).*$", re.MULTILINE)
CODE_SPAN = re.compile(r"(`+).+?\1", re.DOTALL)
LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$", re.MULTILINE)


def prose(text: str) -> str:
    """Return a page's text without its code blocks and code spans."""
    text = FENCE.sub("", text)
    return CODE_SPAN.sub("", INDENTED_CODE.sub("", text))


def anchor(heading: str) -> str:
    """Return the anchor GitHub gives a heading: lower case, punctuation dropped."""
    words = re.sub(r"[^\w\- ]", "", heading.replace("`", "").lower())
    return words.replace(" ", "-")


def anchors(page: Path) -> set:
    """Return every heading anchor of a page, repeated headings numbered as GitHub does."""
    seen: dict = {}
    found = set()
    for heading in HEADING.findall(FENCE.sub("", page.read_text(encoding="utf-8"))):
        slug = anchor(heading)
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        found.add(slug if count == 0 else f"{slug}-{count}")
    return found


def broken_links(page: Path, root: Path) -> list:
    """Return the relative links of a page whose file or anchor does not exist."""
    broken = []
    for target in LINK.findall(prose(page.read_text(encoding="utf-8"))):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):
            continue  # https:, mailto:: not a file of the repository
        path, _, fragment = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists() or root.resolve() not in [file, *file.parents]:
            broken.append(f"{target} (no file {file})")
        elif fragment and file.suffix == ".md" and fragment not in anchors(file):
            broken.append(f"{target} (no heading #{fragment} in {file.name})")
    return broken


@pytest.mark.parametrize("page", PAGES, ids=lambda page: str(page.relative_to(ROOT)))
def test_every_relative_link_of_the_page_resolves(page):
    assert broken_links(page, ROOT) == []


def test_a_missing_file_or_heading_is_reported_and_code_is_not_read_as_links(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "other.md").write_text("# Other page\n\n## The `walk.gif`: in 3D\n")
    page = tmp_path / "README.md"
    page.write_text(
        "[ok](docs/other.md#the-walkgif-in-3d) [top](#title) [web](https://example.org/x)\n"
        "# Title\n"
        "[gone](docs/missing.md) [no heading](docs/other.md#nowhere) `[code](nope.md)`\n"
        "\n    [indented code](nope.md)\n\n```\n[fenced](nope.md)\n```\n")
    assert broken_links(page, tmp_path) == [
        f"docs/missing.md (no file {tmp_path / 'docs' / 'missing.md'})",
        "docs/other.md#nowhere (no heading #nowhere in other.md)"]
