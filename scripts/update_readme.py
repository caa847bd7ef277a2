"""Copy the benchmark tables from ``benchmarks/results/*.md`` into the README.

Each ``<!-- results:NAME:N -->`` … ``<!-- /results -->`` block of README.md is replaced by
``benchmarks/results/NAME.md`` from after its heading through the end of its N-th table (the
details below stay in the file), so the README's figures are always those the benchmark scripts
wrote. Usage: ``python scripts/update_readme.py``.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def body(name: str, tables: int) -> str:
    lines = (ROOT / "benchmarks" / "results" / f"{name}.md").read_text().strip().splitlines()
    if lines and lines[0].startswith("#"):
        lines = lines[1:]
    out: list[str] = []
    seen, inside = 0, False
    for line in lines:
        is_row = line.startswith("|")
        if inside and not is_row:
            seen += 1
            if seen == tables:
                break
        inside = is_row
        out.append(line)
    return "\n".join(out).strip()


def main() -> None:
    readme = ROOT / "README.md"
    text = readme.read_text()

    def fill(match: re.Match[str]) -> str:
        name, tables = match.group(1), int(match.group(2))
        return f"<!-- results:{name}:{tables} -->\n{body(name, tables)}\n<!-- /results -->"

    pattern = r"<!-- results:([\w-]+):(\d+) -->.*?<!-- /results -->"
    text = re.sub(pattern, fill, text, flags=re.S)
    # The snippet's output block is what the snippet prints (tests/test_readme.py checks it).
    snippet = re.compile(r"(<!-- snippet -->\s*```python\n)(.*?)(```\s*```text\n)(.*?)(```)", re.S)
    match = snippet.search(text)
    if match is not None:
        out = subprocess.run([sys.executable, "-c", match.group(2)], capture_output=True, text=True,
                             check=True, cwd=ROOT).stdout
        text = text[: match.start(4)] + out + text[match.end(4):]
    readme.write_text(text)


if __name__ == "__main__":
    main()
