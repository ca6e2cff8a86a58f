"""The reported Table I is one table: the README and docs/experiments.md show the same rows."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _table1_rows(path: Path) -> list[str]:
    """The rows of the first Table I (the five-method layout) in a Markdown file."""
    lines = path.read_text(encoding="utf-8").splitlines()
    start = lines.index("| Experiment | CIC | DMP | ProMP | ProDMP | FA-ProDMP |")
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("| "):
            break
        rows.append(line)
    return rows


def test_readme_and_experiments_doc_show_the_same_table1():
    readme, doc = _table1_rows(ROOT / "README.md"), _table1_rows(ROOT / "docs" / "experiments.md")
    assert [r.split(" | ")[0] for r in readme] == ["| 1. Demonstration replay", "| 2. Vertical force adaptation",
                                                  "| 3. Horizontal position adaptation", "| 4. Electrical power plug"]
    assert readme == doc


# A cross-reference names a page and a section: `docs/simulation.md, "Rate dependence"`, possibly
# broken over lines (and over `#:` comment leaders in the code).
_CROSS_REFERENCE = re.compile(r'(?:docs/)?([\w-]+\.md),\s+"([^"]+)"')
# Within a page: `"Where the plan ends" below`.
_LOCAL_REFERENCE = re.compile(r'"([A-Z][^"]{3,80})"\s+(?:below|above)\b')


def _squash(text: str) -> str:
    return re.sub(r"\s+(?:#:?\s+)?", " ", text).strip()


def _sections(page: Path) -> list[str]:
    """What a reference may name: the page's headings and its bold lead-ins (`**Tenth validation ...**`)."""
    text = page.read_text(encoding="utf-8")
    heads = re.findall(r"^#+\s+(.*)$", text, re.M)
    bolds = re.findall(r"\*\*([^*]+)\*\*", text)
    return [_squash(s) for s in heads + bolds]


def _package_sources() -> list[Path]:
    """The README and every Python and Markdown file of the project's own folders (no venv, no build)."""
    found = [ROOT / "README.md"]
    for folder in ("docs", "poempel_cad", "poempel_sim", "faprodmp", "benchmarks", "tests"):
        for pattern in ("*.py", "*.md"):
            found.extend((ROOT / folder).rglob(pattern))
    return sorted(found)


def test_every_named_section_of_a_doc_page_exists():
    """A reference like `docs/diagnosis.md, "Groove fit tried"` names a section the page has."""
    missing = []
    for source in _package_sources():
        text = source.read_text(encoding="utf-8")
        for page_name, section in _CROSS_REFERENCE.findall(text):
            page = ROOT / "docs" / page_name
            if page_name == "README.md":
                page = ROOT / page_name
            if not page.exists():
                missing.append(f"{source.relative_to(ROOT)}: no page {page_name}")
                continue
            name = _squash(section)
            if not any(s.startswith(name) for s in _sections(page)):
                missing.append(f"{source.relative_to(ROOT)}: {page_name} has no section {name!r}")
    for page in sorted((ROOT / "docs").glob("*.md")):
        sections = _sections(page)
        for section in _LOCAL_REFERENCE.findall(page.read_text(encoding="utf-8")):
            if not any(s.startswith(_squash(section)) for s in sections):
                missing.append(f"docs/{page.name}: no section {_squash(section)!r} on the same page")
    assert missing == []
