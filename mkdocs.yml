site_name: tmeasy-sym
site_description: >-
  The TMeasy handling tire model with first-order dynamic forces and a smooth
  transition to stand-still, as a symbolic CasADi model
repo_url: https://github.com/tmeasy-sym/tmeasy-sym
repo_name: tmeasy-sym/tmeasy-sym
edit_uri: ""
copyright: Copyright &copy; 2026, the tmeasy-sym developers (BSD-3-Clause)

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    scheme: default
  # The system's fonts: no font is loaded from another host (the site works offline).
  font: false

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

extra_javascript:
  - javascripts/mathjax.js
  # MathJax 3, copied into the site by docs/hooks/offline.py.
  - assets/mathjax/tex-mml-chtml.js

hooks:
  - docs/hooks/offline.py

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_cli.py
        - docs/gen_api.py
        - docs/gen_figures.py
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            # The project's docstrings as written: Sphinx roles become links,
            # prose Returns sections descriptions (docs/hooks/griffe_docstrings.py).
            extensions:
              - docs/hooks/griffe_docstrings.py:ProjectDocstrings
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            filters: ["!^_"]

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Gallery: gallery.md
  - The model:
      - Conventions and signs: model/conventions.md
      - Steady-state characteristic: model/characteristic.md
      - Load dependence: model/load.md
      - Normalized and generalized slip: model/slip.md
      - Deflection dynamics: model/dynamics.md
      - Bore torque and parking: model/bore.md
      - Regularizations: model/regularization.md
      - Wheel and brake: model/wheel.md
      - The quarter car and Fig. 5: model/quarter_car.md
      - The two-track vehicle: model/vehicle.md
      - Contact geometry and normal force: model/contact.md
      - Moments, camber, load cap: model/moments.md
      - Migrating from Chrono: model/chrono.md
      - The Magic Formula from .tir files: model/magic_formula.md
      - The engineer's guess from a tire size: model/guess.md
      - Fitting TMeasy to a .tir file or measurements: model/fit.md
  - Braking OCP: ocp.md
  - Your own optimal control problem: own_ocp.md
  - Double lane change OCP: lane_change.md
  - Closed-loop braking (NMPC): closed_loop.md
  - Sensitivities: studies.md
  - Global sensitivity: gsa.md
  - Command line: cli.md
  - Architecture: architecture.md
  - API reference:
      - tmeasy_sym: api/tmeasy_sym.md
      - tmeasy_sym.laws: api/laws.md
      - tmeasy_sym.model: api/model.md
      - tmeasy_sym.params: api/params.md
      - tmeasy_sym.road: api/road.md
      - tmeasy_sym.sim: api/sim.md
      - tmeasy_sym.codegen: api/codegen.md
      - tmeasy_sym.fit: api/fit.md
      - tmeasy_sym.fmu: api/fmu.md
      - tmeasy_sym.cli: api/cli.md
      - ocp: api/ocp.md
      - studies: api/studies.md
  - References: references.md
  - Changelog: changelog.md

exclude_docs: |
  gen_*.py
  hooks/
