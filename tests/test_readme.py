"""The README's snippet runs and prints exactly the output the README shows."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"


def _blocks():
    text = README.read_text()
    match = re.search(r"<!-- snippet -->\s*```python\n(.*?)```\s*```text\n(.*?)```", text, re.S)
    if match is None:
        pytest.fail("README has no snippet block followed by its output")
    return match.group(1), match.group(2)


def test_readme_snippet_prints_what_the_readme_shows():
    code, shown = _blocks()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True)
    assert out.stdout.strip() == shown.strip()


def test_readme_names_the_two_set_up_commands():
    text = README.read_text()
    assert "bash scripts/test.sh" in text
    assert "tossopt throw" in text
