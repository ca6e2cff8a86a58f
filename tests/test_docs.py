"""The reported Table I is one table: the README and docs/experiments.md show the same rows."""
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
