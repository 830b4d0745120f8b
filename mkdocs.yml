# The documentation site: `make docs` builds it into target/site/ (mkdocs-material, --strict).
site_name: paretoswarm
site_description: Pareto-optimal coordination of robot fleets in 3D grid worlds
docs_dir: docs
site_dir: target/site
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
nav:
  - Home: index.md
  - Coordination (the seed's method): coordination.md
  - MAPF (the scale planner): mapf.md
  - Pareto fronts: pareto.md
  - Execution: execution.md
  - Flight (smooth trajectories): flight.md
  - The fleet model: fleet.md
  - File formats: formats.md
  - Command line: cli.md
  - Sweeps: sweeps.md
  - Reliability: reliability.md
  - Benchmarks: benchmarks.md
  - Design: design.md
validation:
  # flight.md is another page's work in progress: the nav may name it before it exists.
  nav:
    not_found: info
  links:
    not_found: warn
    anchors: warn
