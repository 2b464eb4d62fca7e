site_name: activetissue
site_description: >-
  The minimal active adhesive sphere model of 3D embryonic tissue (Schötz, Lanio, Talbot &
  Manning 2013): simulation, glassy dynamics of cell tracks, calibration and predictions.
docs_dir: docs
site_dir: site
# Pages link to page.html, so the built site reads as plain files from site/ (no server).
use_directory_urls: false
strict: true

theme:
  name: material
  font: false          # system fonts: no request to a font server, the site works offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: teal
      toggle:
        icon: material/brightness-7
        name: dark mode
    - scheme: slate
      primary: teal
      toggle:
        icon: material/brightness-4
        name: light mode

nav:
  - Home: index.md
  - The model: model.md
  - Tutorials:
      - First simulation: tutorials/first-simulation.md
      - Analysing your own tracks: tutorials/your-tracks.md
      - From microscopy to tracks: tutorials/microscopy.md
      - Calibrating to your tissue: tutorials/calibration.md
      - Compression and fusion: tutorials/predictions.md
      - Sweeps on a laptop and on a cluster: tutorials/sweeps.md
  - Reproducing the paper: reproduction.md
  - Performance: performance.md
  - Scaling past one machine: scaling.md
  - How activetissue is built: architecture.md
  # The module pages under "API reference" are generated from extra.api_modules below
  # (docs/hooks/api_pages.py); api/index.md documents the top-level names.
  - API reference:
      - Notebook API: api/index.md
  - CLI reference: cli.md

not_in_nav: |
  tracking.md

exclude_docs: |
  hooks/
  /data/*.json

hooks:
  - docs/hooks/api_pages.py
  - docs/hooks/cli_reference.py
  - docs/hooks/sphinx_roles.py
  # A page whose marked numbers its result files (docs/data/) no longer give fails --strict.
  - docs/hooks/page_numbers.py

plugins:
  - search
  # offline: the site works when its pages are opened as files from site/. Nothing comes
  # from a CDN: the plugin's iframe-worker shim (search from file:// pages) and KaTeX (math)
  # are in docs/assets/vendor/ (python docs/hooks/vendor_assets.py fetches them from npm),
  # named in extra.polyfills, extra_javascript and extra_css below.
  - offline
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            # one parameter a line, formatted by ruff (the docs extra installs it)
            separate_signature: true
            line_length: 72
            signature_crossrefs: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            merge_init_into_class: true
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.superfences
  # $...$ and $$...$$ become math, drawn by the vendored KaTeX (docs/javascripts/math.js)
  - pymdownx.arithmatex:
      generic: true

extra_javascript:
  - assets/vendor/katex/katex.min.js
  - javascripts/math.js

extra_css:
  - assets/vendor/katex/katex.min.css
  - stylesheets/extra.css

extra:
  # Loaded in every page's <head>. Naming an iframe-worker script here keeps the offline
  # plugin from adding its own from unpkg.com.
  polyfills:
    - assets/vendor/iframe-worker/index.js
  # The one list of modules documented under "API reference", one page each, grouped by
  # section. When a module moves, fix its dotted path here (and nowhere else).
  api_modules:
    Model:
      - activetissue.model.parameters
      - activetissue.model.integrator
      - activetissue.model.state
      - activetissue.model.walls
    Units, presets, errors:
      - activetissue.options
      - activetissue.units
      - activetissue.presets
      - activetissue.errors
    Run loop and assays:
      - activetissue.simulation
      - activetissue.simulation.actions
      - activetissue.assays.registry
      - activetissue.assays.droplet
      - activetissue.assays.droplet.options
      - activetissue.assays.droplet.setup
      - activetissue.assays.droplet.record
      - activetissue.assays.droplet.run
      - activetissue.assays.droplet.measure
      - activetissue.assays.droplet.write
      - activetissue.assays.run
      - activetissue.assays.run.options
      - activetissue.assays.run.setup
      - activetissue.assays.run.record
      - activetissue.assays.run.run
      - activetissue.assays.run.measure
      - activetissue.assays.run.write
      - activetissue.assays.compression
      - activetissue.assays.compression.options
      - activetissue.assays.compression.setup
      - activetissue.assays.compression.record
      - activetissue.assays.compression.run
      - activetissue.assays.compression.measure
      - activetissue.assays.compression.write
      - activetissue.assays.compression.reanalyze
      - activetissue.assays.compression.curve
      - activetissue.assays.compression.curve_options
      - activetissue.assays.fusion
      - activetissue.assays.fusion.options
      - activetissue.assays.fusion.setup
      - activetissue.assays.fusion.record
      - activetissue.assays.fusion.run
      - activetissue.assays.fusion.measure
      - activetissue.assays.fusion.write
      - activetissue.assays.fusion.movie
      - activetissue.assays.tension
      - activetissue.assays.tension.options
      - activetissue.assays.tension.setup
      - activetissue.assays.tension.record
      - activetissue.assays.tension.run
      - activetissue.assays.tension.measure
      - activetissue.assays.tension.write
      - activetissue.assays.common
    File pipelines:
      - activetissue.pipelines.analyze
      - activetissue.pipelines.analysis_options
      - activetissue.pipelines.track
      - activetissue.pipelines.tracking_options
      - activetissue.pipelines.render
      - activetissue.pipelines.render_options
      - activetissue.pipelines.predict
      - activetissue.pipelines.predict_options
    Analysis:
      - activetissue.analysis.glassy
      - activetissue.analysis.glassy_options
      - activetissue.analysis.msd
      - activetissue.analysis.dynamics
      - activetissue.analysis.structure
      - activetissue.analysis.compression
      - activetissue.analysis.fusion
    Figures:
      - activetissue.plots.figures
      - activetissue.plots.dynamics
      - activetissue.plots.assays
      - activetissue.plots.tension
      - activetissue.plots.predictions
      - activetissue.plots.tracking
    Images:
      - activetissue.imaging.render
      - activetissue.imaging.nuclei
    Input and output:
      - activetissue.io.tracks
      - activetissue.io.trajectory
    Sweeps:
      - activetissue.sweep.spec
      - activetissue.sweep.execute
      - activetissue.sweep.store
      - activetissue.sweep.phase
      - activetissue.sweep.observables
      - activetissue.sweep.calibrate
      - activetissue.sweep.calibration_options
      - activetissue.sweep.calibration_grid
      - activetissue.sweep.targets
      - activetissue.sweep.refine
      - activetissue.sweep.sensitivity
      - activetissue.sweep.sensitivity_options
      - activetissue.sweep.report
    Reproduction:
      - activetissue.reproduce.options
