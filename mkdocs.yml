# skylight's manual: `make docs` builds it into site/ with warnings as errors (mkdocs build --strict).
site_name: skylight
site_description: Calibrated daylighting in Blender - image-based and CIE skies, renders in cd/m2 and lux
docs_dir: docs
site_dir: site
theme:
  name: readthedocs
extra_css:
  - css/wrap-tables.css
hooks:
  - docs/hooks/cli_pages.py
exclude_docs: |
  hooks/
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_submodules: true
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
nav:
  - Home: index.md
  - Getting started:
      - Set-up and tests: install.md
      - Install in Blender: install-blender.md
      - The Daylight tab: daylight-tab.md
      - Lens options in Blender: lens-options.md
      - Conventions: conventions.md
  - Guide:
      - Skies: skies.md
      - Weather skies a modeller can match: weather-skies.md
      - Calibrated renders: render.md
      - Radiance scenes in: radiance-import.md
      - Radiance's materials in Cycles: materials.md
      - Window portals: window-portals.md
      - The daylight-materials check: materials-check.md
      - Image-based skies: image-based-skies.md
      - Which sky was it (fit-sky): fit-sky.md
      - Glare: glare.md
      - Captured against simulated: compare.md
      - HDR assembly: hdr-assembly.md
      - Annual daylight: annual.md
      - Annual on a cluster: annual-cluster.md
      - Tethered capture and light meters: capture.md
  - Command line: cli/index.md
  - Quality:
      - Reliability: reliability.md
      - Reliability of the command line: reliability-cli.md
      - Validation and benchmarks: validation.md
      - Monte Carlo you can trust: monte-carlo.md
      - Files every tool reads: file-compatibility.md
      - Old spellings: deprecations.md
  - Developers:
      - Layout: layout.md
      - Architecture: architecture.md
      - Python API:
          - api/index.md
          - api/photometry.md
          - api/sky.md
          - api/weather.md
          - api/fisheye.md
          - api/calibration.md
          - api/hdr.md
          - api/ibl.md
          - api/glare.md
          - api/annual.md
          - api/reliability.md
          - api/radiance.md
          - api/skyfit.md
          - api/imageio.md
          - api/sensors.md
