# Documentation site: `mkdocs build --strict --site-dir /tmp/site` (CI: warnings are errors).
# Needs mkdocs, mkdocs-material and mkdocstrings[python]; the API page reads src/ directly.
site_name: apfnav
site_description: Obstacle avoidance for autonomous robots with the potential method
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

nav:
  - Home: index.md
  - Getting started:
      - Installing: install.md
      - The apfnav command: cli.md
      - Seeing a run in the browser: viewer.md
      - Connecting to a vehicle: integration.md
      - Identifying a vehicle: identify.md
      - Your own controller: custom-controller.md
  - Design:
      - Architecture: architecture.md
      - The controller: controller.md
      - Designing the parameters: design.md
      - Numerics: numerics.md
      - Reliability: reliability.md
      - Performance: performance.md
      - The compiled engine: engine.md
      - Vehicle models: vehicles.md
  - Simulation and experiments:
      - Scenario file format: scenario-format.md
      - Batch runs and reports: batch.md
      - Tuning on training worlds: tune.md
      - Experiments and results: experiments.md
      - Experiments log: experiments-log.md
      - BARN benchmark: barn.md
      - Gymnasium environment: gym.md
  - API reference: api.md

exclude_docs: |
  scripts/
  _hooks/

hooks:
  - docs/_hooks/sphinx_roles.py

validation:
  nav:
    omitted_files: info
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - attr_list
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
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
