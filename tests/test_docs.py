"""Every Python snippet of the README and of docs/ runs, each file's snippets in turn in one namespace, from the
repository's root (so that the paths they name resolve); every relative link of the project's markdown pages
resolves."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SNIPPET = re.compile(r"```python\n(.*?)```", re.DOTALL)


def snippets(page: Path) -> list[str]:
    """Return the Python code blocks of a markdown page, in order."""
    return SNIPPET.findall(page.read_text())


@pytest.mark.parametrize("page", [p for p in PAGES if snippets(p)], ids=lambda p: str(p.relative_to(ROOT)))
def test_the_pages_snippets_run(page: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("SDL_VIDEODRIVER", os.environ.get("SDL_VIDEODRIVER", "dummy"))
    namespace: dict[str, object] = {"__name__": "__snippet__"}
    for i, code in enumerate(snippets(page)):
        exec(compile(code, f"{page.name} snippet {i + 1}", "exec"), namespace)


def test_snippets_are_found() -> None:
    assert sum(len(snippets(page)) for page in PAGES) >= 4


MARKDOWN = sorted(p for p in ROOT.rglob("*.md") if not ({".venv", ".git", "node_modules"} & set(p.parts)))
LINK = re.compile(r"\]\(([^)\s]+)\)")


def anchors(page: Path) -> set[str]:
    """Return the anchors of a markdown page's headings, as GitHub makes them (a repeated one gets -1, -2, ...)."""
    found: set[str] = set()
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.DOTALL)
    for heading in re.findall(r"^#+ (.+)$", text, flags=re.MULTILINE):
        slug = re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")
        anchor, n = slug, 0
        while anchor in found:
            n += 1
            anchor = f"{slug}-{n}"
        found.add(anchor)
    return found


@pytest.mark.parametrize("page", MARKDOWN, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_pages_links_resolve(page: Path) -> None:
    """Every relative link of a page names a file that exists, and an anchor of a markdown page one of its
    headings."""
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.DOTALL)
    broken = []
    for target in LINK.findall(text):
        if re.match(r"[a-z]+:", target):  # https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists() or (anchor and file.suffix == ".md" and anchor not in anchors(file)):
            broken.append(target)
    assert not broken, f"{page.relative_to(ROOT)}: links that resolve to nothing: {broken}"
