site_name: drill_env
site_description: A Gymnasium environment and toolkit for drilling-control research
repo_name: drill_env
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
  palette:
    - scheme: default
      primary: brown
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 2
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
exclude_docs: |
  results/
nav:
  - Home: index.md
  - Install: install.md
  - Quick start: quickstart.md
  - Environments and tasks: envs.md
  - The model in one page: model.md
  - Physics specification: physics.md
  - Estimation in the loop: estimation.md
  - Observer benchmarks: observer-benchmarks.md
  - Reproducing the paper: paper.md
  - Real drilling logs: real-logs.md
  - The driller's console: console.md
  - Agents, training and the RL benchmark: rl.md
  - Performance: performance.md
  - Scaling out: scaling.md
  - Faults and resume: faults.md
  - Architecture: architecture.md
  - Development: development.md
  - API reference: api.md
  - Changelog: changelog.md
