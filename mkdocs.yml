# The documentation site: python -m mkdocs build --strict (into site/), python -m mkdocs serve to browse.
# Requires the docs extra: python -m pip install -e '.[docs]'.
site_name: cceea
site_description: D++ with Dirichlet-multinomial counterfactual selection (DMCS), evolved by cooperative coevolution
docs_dir: docs
site_dir: site
# not pages of the site: the hooks that build it, and the results a tutorial run from docs/ leaves there
exclude_docs: |
  hooks/
  results/

theme:
  name: material
  # the system's fonts: the site loads nothing from outside itself (it works offline, and in the test's browser)
  font: false
  features:
    - navigation.sections
    - navigation.top
    - navigation.tracking
    - navigation.footer
    - toc.follow
    - search.suggest
    - search.highlight
    - content.code.copy
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      toggle: {icon: material/weather-night, name: Dark mode}
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      toggle: {icon: material/weather-sunny, name: Light mode}

nav:
  - Home: index.md
  - User guide:
      - guide/install.md
      - guide/quickstart.md
      - guide/configs.md
      - guide/cli.md
      - guide/learners.md
      - guide/selectors.md
      - guide/sweeps.md
      - guide/statistics.md
      - guide/reports.md
      - guide/parallel.md
      - guide/pettingzoo.md
      - guide/extending.md
      - guide/planner.md
      - guide/performance.md
      - guide/testing.md
      - guide/decisions.md
  - Tutorial: tutorial.ipynb
  - Reproduction: reproduction.md
  - Design: design.md
  - API reference:
      - reference/cceea.md
      - reference/running.md
      - reference/learners.md
      - reference/loop.md
      - reference/sweep.md
      - reference/analysis.md
      - reference/bench.md
      - reference/cfselectors.md
      - reference/domains.md

# Links. Every link check is a warning, so --strict fails on a broken link, a link to a missing anchor or a
# page left out of the nav. README.md and REPRODUCTION.md are written for a clone and included into
# index.md and reproduction.md (the include plugin rewrites their relative links); docs/hooks/links.py then
# points their links to README.md / REPRODUCTION.md at those pages, and their links to other repository
# files outside docs/ (runs/*.yaml, cceea/*.py, ...) at copies of those files in the site (site/source/...),
# since such files cannot be pages. A link to a file that does not exist stays as written and fails.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  not_found: warn

hooks:
  - docs/hooks/links.py

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - footnotes
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite

plugins:
  - search
  - include-markdown:
      rewrite_relative_urls: true
  - mkdocs-jupyter:
      execute: false
      # the nav's "Tutorial" names the page, not the notebook's first heading
      ignore_h1_titles: true
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_section_style: table
            extensions:
              - docs/hooks/sphinx_roles.py
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            show_signature: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            merge_init_into_class: true
            show_source: false
            show_symbol_type_heading: true
            show_symbol_type_toc: true
