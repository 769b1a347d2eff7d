site_name: dcr-opt
site_description: Optimisation models for data collection in robotic sensor networks
docs_dir: docs
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions:
  - admonition
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
extra_javascript:
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - markdown-exec
nav:
  - Home: index.md
  - Tutorials:
      - Quick start: tutorials/01-quick-start.md
      - Comparing formulations: tutorials/02-formulations.md
      - Warm starts: tutorials/03-warm-starts.md
      - BC-CSP against BC-TSP: tutorials/04-csp-vs-tsp.md
      - Network longevity: tutorials/05-longevity.md
      - Reproducing the thesis: tutorials/06-thesis.md
      - Benchmarks from the literature: tutorials/07-literature.md
      - Extending the toolkit: tutorials/08-extending.md
      - Formulation strength: tutorials/09-formulation-strength.md
  - Reference:
      - File formats: formats.md
      - Energy models: energy.md
      - Results and gaps: results.md
      - Exact models: models.md
      - Deviations from the thesis: deviations.md
      - Network longevity: longevity.md
      - The gap report: gap_report.md
      - Benchmarks and decisions: benchmarks.md
      - Python API: reference/api.md
      - Command line: reference/cli.md
  - Reports:
      - Built-in example: example-report/report.md
      - Thesis preset: thesis-report/report.md
exclude_docs: |
  *.jsonl
  oplib/
  *.csv
