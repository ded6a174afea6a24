# The documentation site: mkdocs build --strict (CI) turns every warning, a broken internal link
# or anchor among them, into an error. pip install -e ".[docs]"; mkdocs serve previews it.
site_name: evcorridor
site_description: A benchmark for getting ambulances through signalized city traffic faster
docs_dir: docs
strict: true
exclude_docs: |
  hooks/
theme:
  name: material
  font: false  # system fonts: the site loads nothing from other servers
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Getting started: index.md
  - Environments:
      - Overview: environments.md
      - Intersection: environments/intersection.md
      - Corridor: environments/corridor.md
      - Grid: environments/grid.md
      - Arterial: environments/arterial.md
      - Roundabout: environments/roundabout.md
      - "RESCO: cologne1": environments/resco-cologne1.md
      - "RESCO: cologne3": environments/resco-cologne3.md
      - "RESCO: cologne8": environments/resco-cologne8.md
      - "RESCO: ingolstadt1": environments/resco-ingolstadt1.md
      - "RESCO: ingolstadt7": environments/resco-ingolstadt7.md
      - "RESCO: ingolstadt21": environments/resco-ingolstadt21.md
      - "RESCO: grid4x4": environments/resco-grid4x4.md
      - "RESCO: arterial4x4": environments/resco-arterial4x4.md
  - Traffic model: traffic-model.md
  - Metrics: metrics.md
  - Controllers and recommendations: controllers.md
  - Learned controllers: learning.md
  - Leaderboard: leaderboard.md
  - Results: results.md
  - Tutorials:
      - 1. A first episode, on video: tutorials/first-episode.md
      - 2. Your own controller: tutorials/own-controller.md
      - 3. Train DQN: tutorials/train-dqn.md
      - 4. A custom scenario: tutorials/custom-scenario.md
      - 5. One agent per signal: tutorials/multi-agent.md
      - 6. Recommendations and their effect: tutorials/recommendations.md
  - Architecture: architecture.md
  - API reference: api.md
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
hooks:
  - docs/hooks/doctest_fences.py
  - docs/hooks/leaderboard_page.py
  - docs/hooks/env_pages.py
extra_javascript:
  - javascripts/results.js
extra_css:
  - stylesheets/results.css
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            show_source: false
            heading_level: 3
            members_order: source
            docstring_style: sphinx
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
