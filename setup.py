"""setuptools' package list, found from the folders; ``pyproject.toml`` holds the rest.

``models/`` and ``heuristics/`` live at the top of the repository but ship inside the
``dcr_opt`` namespace (``dcr_opt.models``, ``dcr_opt.heuristics``), so that installing never
adds generic top-level ``models`` or ``heuristics`` modules to site-packages. Every folder
with an ``__init__.py`` below the three roots is a package: a new subpackage cannot
silently leave the wheel.
"""

from setuptools import find_packages, setup

ROOTS = {"dcr_opt": "dcr_opt", "dcr_opt.models": "models", "dcr_opt.heuristics": "heuristics"}

setup(
    package_dir=ROOTS,
    packages=[f"{name}.{sub}" if sub else name
              for name, folder in ROOTS.items() for sub in ("", *find_packages(folder))],
)
