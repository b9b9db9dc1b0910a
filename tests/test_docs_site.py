"""The documentation site: its build command is the one CI runs, and its API page is complete.

The build itself (``sphinx -W --keep-going``, which executes the gallery) runs in
``.ci/run``, after the tests, so that it finds the numba cache the tests filled.
"""

from __future__ import annotations

import re
from pathlib import Path

import nlqr

ROOT = Path(__file__).resolve().parents[1]
BUILD = ".venv/bin/python -m sphinx -W --keep-going -b html docs docs/_build/html"


def test_ci_builds_the_site_with_warnings_as_errors():
    assert BUILD in (ROOT / ".ci" / "run").read_text().splitlines()
    assert BUILD in (ROOT / "docs" / "getting_started.md").read_text()


def test_readme_says_where_the_site_is_and_how_to_build_it():
    text = (ROOT / "README.md").read_text()
    assert "docs/_build/html/index.html" in text
    assert BUILD.replace(".venv/bin/python", "python") in text or BUILD in text


def test_api_page_lists_the_whole_public_namespace():
    listed = set(re.findall(r"^   (\w+)$", (ROOT / "docs" / "api.md").read_text(), re.M))
    public = {name for name in nlqr.__all__ if not name.startswith("__")}
    assert public <= listed, f"docs/api.md does not list {sorted(public - listed)}"


def test_every_gallery_example_is_listed_with_a_title():
    for script in sorted((ROOT / "docs" / "gallery_src").glob("plot_*.py")):
        head = script.read_text().split('"""')[1].strip().splitlines()
        assert len(head) >= 2 and set(head[1]) == {"="}, f"{script.name}: no title"
