"""The docs site builds with ``mkdocs build --strict``: no page missing from the nav, no broken
link or anchor; the README's links resolve and its two commands are the ones CI runs."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from repo import ROOT

pytest.importorskip("mkdocs")


def test_the_docs_site_builds_strictly(tmp_path):
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet",
                           "--site-dir", str(tmp_path / "site")],
                          cwd=ROOT, capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (tmp_path / "site" / "index.html").is_file()
    assert (tmp_path / "site" / "parameters" / "index.html").is_file()


def test_every_relative_link_in_the_readme_resolves():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    links = [target.split("#")[0] for target in re.findall(r"\]\(([^)\s]+)\)", text)]
    local = [t for t in links if t and not re.match(r"[a-z]+:", t)]
    assert local, "the README links to its docs pages"
    missing = [t for t in local if not (ROOT / t).exists()]
    assert not missing, f"README.md links to missing files: {missing}"


def test_the_readme_is_a_short_guide_with_the_ci_command():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 220
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    # CI installs the test extra and runs the README's test command
    assert 'pip install -q ".[test]" && python -m pytest -q' in text
    assert 'pip install --quiet ".[test]"' in ci and "\npython -m pytest -q\n" in ci
    assert "homing-sitl --spawn-controller --x0 chi0w --lambda 0.05" in text
    assert not re.search(r"^#+ .*issue #\d+", text, re.MULTILINE | re.IGNORECASE)
