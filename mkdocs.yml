# MkDocs rather than Sphinx: the pages are already Markdown, and mkdocstrings
# renders the numpydoc docstrings without a second markup language.
# Build with `mkdocs build --strict` (every warning is an error; CI does this).
site_name: cpptp
site_description: Time-optimal robot motion along paths, point-to-point by moving intermediate points, checked against optimal control
docs_dir: docs
site_dir: site
theme:
  name: readthedocs
nav:
  - Home: README.md
  - Theory: theory.md
  - How-to:
      - Robots: robots.md
      - Paths: paths.md
      - Continuous path (DP): cp.md
      - Point to point: ptp.md
      - Optimal control: ocp.md
      - NMPC: mpc.md
      - The cpptp command: cli.md
      - Results and options: results.md
      - Errors: errors.md
  - Benchmarks: benchmarks.md
  - API reference: api.md
markdown_extensions:
  - tables
  - toc:
      permalink: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
hooks:
  - tools/mkdocs_hooks.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
            filters: ["!^_"]
