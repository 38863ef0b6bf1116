site_name: wmm
site_description: Planning and control of wheeled mobile manipulators (IMECE2014-38639) on Pinocchio
repo_url: https://github.com/wmm-developers/wmm
strict: true
docs_dir: docs
exclude_docs: |
  data/
  make_results.py
  griffe_rst.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences

extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              ignore_init_summary: true
              # The types are the signatures' annotations, shown beside the names.
              warn_missing_types: false
              # Some Args entries document two names at once ("q, v: ..."), which Google
              # style does not parse as two; listed in the docs build's report.
              warn_unknown_params: false
            extensions:
              - docs/griffe_rst.py:RstToMarkdown
            members_order: source
            # Built and LoadedRun document several attributes per Attributes: entry,
            # which the Google parser refuses (wmm/scenario/build.py, wmm/viz/runs.py).
            filters: ["!^_", "!^Built$", "!^LoadedRun$"]
            show_root_heading: true
            show_source: false
            show_submodules: false
            show_if_no_docstring: false
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            heading_level: 2

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Tutorials:
      - Your first scenario: tutorials/first-scenario.md
      - Your own robot: tutorials/own-robot.md
      - A sweep and its report: tutorials/sweep.md
  - How-to:
      - Obstacles and scenes: howto/obstacles.md
      - Results, plots and summaries: howto/results.md
      - The 3-D view: viewer.md
      - Sweeps, locally or on a cluster: sweeps.md
      - MuJoCo as the plant: howto/mujoco.md
  - Reference:
      - Scenario format: scenarios.md
      - Command line: cli.md
      - "wmm check: a robot before its first run": check.md
      - Parameters: parameters.md
      - Model conventions and symbols: model.md
      - Errata of the paper: errata.md
      - API:
          - api/index.md
          - wmm.model: api/model.md
          - wmm.control: api/control.md
          - wmm.collision: api/collision.md
          - wmm.planning: api/planning.md
          - wmm.redundancy: api/redundancy.md
          - wmm.sim: api/sim.md
          - wmm.scenario: api/scenario.md
          - wmm.results: api/results.md
          - wmm.sweep: api/sweep.md
          - wmm.scenes: api/scenes.md
          - wmm.baselines: api/baselines.md
          - wmm.viz: api/viz.md
          - wmm.params and wmm.errors: api/params.md
          - wmm.check and wmm.model.compose: api/check.md
  - Explanation:
      - The method: method.md
      - Control and simulation: control.md
      - Collision and distances: collision.md
      - The potential field and the planner: planning.md
      - Redundancy resolution (the GA): redundancy.md
      - The route: route.md
      - The baselines: baselines.md
      - The paper reproduced: reproduction.md
      - Performance: performance.md
      - Benchmark: benchmark.md
      - Results: results.md
