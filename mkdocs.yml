site_name: wmr_mj
site_description: A MuJoCo testbed for slip-compensating trajectory tracking of a differential-drive robot
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
    - search.highlight

hooks:
  - scripts/docs_hooks.py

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
            members_order: source
            show_signature_annotations: true
            separate_signature: true

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Scenarios: scenarios.md
  - Scenario families: families.md
  - The family study: family-study.md
  - Controllers: controllers.md
  - Comparisons and statistics: comparisons.md
  - Sweeps: sweeps.md
  - Tuning: tuning.md
  - Watching a run: watching.md
  - Traces out: traces.md
  - ROS 2 bags: ros.md
  - Output formats: formats.md
  - Gymnasium: gym.md
  - CLI reference: cli.md
  - Input checks and layers: checks.md
  - Physics: physics.md
  - The paper reproduced: paper-reproduction.md
  - Results: results.md
  - Performance: performance.md
  - Architecture: architecture.md
  - API reference: api.md
  - "Lab notebook: paper_tc": paper-tc.md
