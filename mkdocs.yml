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
  - Tutorial: tutorial.md
  - How-to guides:
      - A time-optimal motion along a path: how-to/time-optimal-path.md
      - A point-to-point motion: how-to/point-to-point.md
      - An optimal control problem: how-to/optimal-control.md
      - A robot in closed loop (NMPC): how-to/nmpc.md
      - PtP against optimal control: how-to/compare.md
      - A motion in 3-D (browser): how-to/view-motion.md
      - Your own robot (URDF): how-to/urdf-robot.md
      - A planner's waypoint list: how-to/waypoints.md
      - A task file: how-to/task-file.md
  - Reference:
      - API: api.md
      - The cpptp command: cli.md
      - Task files: task-files.md
      - Results, statuses and options: results.md
      - Trajectories, audit and replay: trajectory.md
      - Robots: robots.md
      - Paths: paths.md
      - The work cell: scene.md
      - Errors: errors.md
  - Explanation:
      - Theory: theory.md
      - The DP along a path: cp.md
      - Point to point: ptp.md
      - Optimal control: ocp.md
      - NMPC: mpc.md
      - How cpptp checks itself: verification.md
      - Benchmarks: benchmarks.md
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
