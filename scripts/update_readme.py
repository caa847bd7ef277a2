"""Copy the benchmark tables from ``benchmarks/results/*.md`` into the README.

Each ``<!-- results:NAME -->`` … ``<!-- /results -->`` block of README.md is replaced by the
body of ``benchmarks/results/NAME.md`` (its first heading dropped), so the README's figures are
always those the benchmark scripts wrote. Usage: ``python scripts/update_readme.py``.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def body(name: str) -> str:
    text = (ROOT / "benchmarks" / "results" / f"{name}.md").read_text().strip()
    lines = text.splitlines()
    if lines and lines[0].startswith("#"):
        lines = lines[1:]
    return "\n".join(lines).strip()


def main() -> None:
    readme = ROOT / "README.md"
    text = readme.read_text()

    def fill(match: re.Match[str]) -> str:
        name = match.group(1)
        return f"<!-- results:{name} -->\n{body(name)}\n<!-- /results -->"

    readme.write_text(re.sub(r"<!-- results:([\w-]+) -->.*?<!-- /results -->", fill, text, flags=re.S))


if __name__ == "__main__":
    main()
