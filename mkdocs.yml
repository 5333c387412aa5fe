site_name: evohum
site_description: Evolutionary behaviour acquisition for a simulated Fujitsu HOAP-1 humanoid (Aydemir & Iba), on an ODE physics core
docs_dir: docs
strict: true
hooks:
  - mkdocs_hooks.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            members_order: source
            show_submodules: false
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
not_in_nav: |
  /studies/
nav:
  - Home: index.md
  - Guide:
      - Install: guide/install.md
      - Quick start: guide/quickstart.md
      - Commands: guide/commands.md
      - Tasks: guide/tasks.md
      - Writing a task: guide/writing-a-task.md
      - Configuration: guide/configuration.md
      - Search algorithms: guide/search.md
      - The chromosome: guide/decoding.md
      - Physics: guide/physics.md
      - Studies: study.md
      - Robustness: guide/robustness.md
      - Robot-ready run: guide/robot-ready.md
      - Engines: guide/engines.md
      - Ray: guide/ray.md
      - Run directory: guide/run-directory.md
      - Sending a trajectory to a robot: guide/robot.md
      - Fuzzing the file readers: guide/fuzzing.md
  - Research:
      - research/index.md
      - Reproduction: research/reproduction.md
      - Results: research/results.md
      - Robustness: research/robustness.md
      - Robot-ready behaviours: research/robot-ready.md
      - Search beyond the paper: research/search.md
      - Benchmarks: benchmarks.md
      - Benchmark history: research/benchmark-history.md
      - Fuzzing results: research/fuzzing.md
  - Reference:
      - evohum: reference/index.md
      - evohum.tasks: reference/tasks.md
      - evohum.search: reference/search.md
      - evohum.physics: reference/physics.md
      - evohum.parallel: reference/parallel.md
      - evohum.run and evohum.analysis: reference/run.md
  - Architecture: architecture.md
  - Changelog: changelog.md
