"""Every tutorial's code runs (the same blocks markdown-exec runs at the site build)."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
BLOCK = re.compile(r"^```python exec=\"true\"[^\n]*\n(.*?)^```", re.S | re.M)


#: Tutorials whose runs take half a minute or more: run with the slow tests (CI runs all).
SLOW = {"09-formulation-strength.md"}


@pytest.mark.parametrize("page", [
    pytest.param(p, marks=pytest.mark.slow) if p.name in SLOW else p
    for p in sorted((DOCS / "tutorials").glob("*.md"))], ids=lambda p: p.name)
def test_tutorial_code_runs(page, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    blocks = BLOCK.findall(page.read_text(encoding="utf-8"))
    assert blocks, f"no executable block in {page.name}"
    namespace: dict = {"__name__": "__tutorial__"}
    for code in blocks:
        exec(compile(code, str(page), "exec"), namespace)
    capsys.readouterr()


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("mkdocs") is None and not os.environ.get("CI"),
                    reason="mkdocs not installed (the test extra installs it)")
def test_strict_docs_build(tmp_path):
    """The site builds with ``--strict`` (links, navigation, the generated API and CLI
    reference). The tutorials' blocks are built as plain code here: executing them is
    :func:`test_tutorial_code_runs`'s job, and running them twice cost about 2 minutes."""
    root = DOCS.parent
    shutil.copy(root / "mkdocs.yml", tmp_path / "mkdocs.yml")
    shutil.copytree(DOCS, tmp_path / "docs")
    for page in (tmp_path / "docs" / "tutorials").glob("*.md"):
        text = page.read_text(encoding="utf-8")
        page.write_text(re.sub(r'^```python exec="true"[^\n]*$', "```python", text,
                               flags=re.M), encoding="utf-8")
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(tmp_path / "site")], cwd=tmp_path, capture_output=True, text=True,
                          env=env)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert (tmp_path / "site" / "reference" / "cli" / "index.html").exists()
    api = (tmp_path / "site" / "reference" / "api" / "index.html").read_text(encoding="utf-8")
    assert "Solve one case exactly" in api  # solve_exact's docstring: the page was generated
    quick = (tmp_path / "site" / "tutorials" / "01-quick-start" / "index.html")
    assert "exec=" not in quick.read_text(encoding="utf-8")
