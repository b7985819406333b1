site_name: cvtsim
site_description: Choose the gearbox ratio behind a centrifugal CVT for the best straight-line acceleration without wheel slip
site_dir: site
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/doctest_fences.py:DoctestFences
            docstring_style: sphinx
            show_submodules: true
            show_source: false
            members_order: source
            heading_level: 2
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guide:
      - The vehicle file: vehicle-file.md
      - The built-in vehicles: vehicles.md
      - The commands: commands.md
      - The app: app.md
      - The model: model.md
      - CVT parts and the shift curve: cvt-parts.md
      - Events (hill, sled): events.md
      - Tuning for the events: tuning.md
      - Under uncertainty: uncertainty.md
      - Calibrating to a logged run: calibration.md
      - Solvers: solvers.md
      - Python API: python-api.md
      - Benchmarks: benchmarks.md
      - Nomenclature: nomenclature.md
  - API reference:
      - reference/index.md
      - cvtsim: reference/cvtsim.md
      - cvtsim.physics: reference/physics.md
      - cvtsim.params: reference/params.md
      - cvtsim.io: reference/io.md
      - cvtsim.model: reference/model.md
      - cvtsim.viz: reference/viz.md
      - cvtsim.results: reference/results.md
      - cvtsim.solvers: reference/solvers.md
      - cvtsim.simulate: reference/simulate.md
      - cvtsim.analysis: reference/analysis.md
      - cvtsim.report: reference/report.md
      - cvtsim.cli: reference/cli.md
exclude_docs: |
  doctest_fences.py
