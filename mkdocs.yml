site_name: lfdkit
site_description: Learning from demonstration for robot arms, composed from plugins with Hydra configs.
docs_dir: docs
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - pymdownx.superfences
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 3
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Orientation, gripper and joints: channels.md
  - Configuration: configuration.md
  - The paper: paper.md
  - The GAN learner: gan.md
  - Learners: learners.md
  - Generalisation: generalisation.md
  - Robots and re-planning: robots.md
  - Manipulation (robosuite): manipulation.md
  - Sweeps and launchers: sweeps.md
  - Run tools: run-tools.md
  - Benchmarks: benchmarks.md
  - Writing plugins: plugins.md
  - Code layout: code-layout.md
  - Guarantees: guarantees.md
  - Development: development.md
  - API reference: api.md
