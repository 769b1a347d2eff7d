"""Build a wheel and install it into a fresh virtual environment (slow: ~15 s)."""

import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_wheel_ships_namespaced_packages(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "-q",
                    "-w", str(tmp_path / "dist")], check=True)
    wheel = next((tmp_path / "dist").glob("dcr_opt-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names}
    assert "models" not in tops and "heuristics" not in tops
    assert "dcr_opt/models/__init__.py" in names and "dcr_opt/heuristics/greedy.py" in names
    assert "dcr_opt/data/example.json" in names and "dcr_opt/data/networks/N1.txt" in names

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    # The running interpreter's site-packages provide the heavy dependencies (a plain path
    # entry: its .pth files, such as an editable install's finder, are not processed).
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()"
                           "['purelib'])"], check=True, capture_output=True, text=True)
    parent = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    Path(site.stdout.strip(), "_parent_deps.pth").write_text("\n".join(sorted(parent)) + "\n")
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--ignore-installed",
                    str(wheel)], check=True)
    code = ("import dcr_opt, dcr_opt.models, dcr_opt.heuristics, importlib.util as u, sys;"
            "assert dcr_opt.__file__.startswith(sys.prefix), dcr_opt.__file__;"
            "assert u.find_spec('models') is None and u.find_spec('heuristics') is None;"
            "from dcr_opt.registry import methods; assert 'greedy2' in methods()")
    subprocess.run([str(py), "-c", code], check=True, cwd=tmp_path)
    out = subprocess.run([str(venv / "bin" / "dcr-opt"), "solve", "@example", "--json"],
                         check=True, capture_output=True, text=True, cwd=tmp_path)
    assert '"validated": true' in out.stdout
    # the main job's machinery (store, report, packaged known values) from the wheel alone
    subprocess.run([str(venv / "bin" / "dcr-opt"), "gap-report", "@example", "--budgets", "30Wh",
                    "--methods", "greedy2,lazy", "--out", str(tmp_path / "gr"), "--quiet",
                    "--no-plots", "--jobs", "1"], check=True, capture_output=True, cwd=tmp_path)
    assert (tmp_path / "gr" / "report.md").exists()
