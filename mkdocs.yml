# The manual: `make docs` builds it into out/site (mkdocs build --strict); tests/test_docs.py builds
# it in strict mode and runs its examples.
site_name: mmsgen
site_description: Symbolic dynamics of mobile multibody systems with persistent contacts, emitted as C
docs_dir: docs
site_dir: out/site
strict: true
theme:
  name: mkdocs
  navigation_depth: 3
  highlightjs: false        # highlight.js comes from a CDN: the manual is highlighted offline, by Pygments
# pages as page.html, not page/index.html: the built manual reads from file:// as from a server
use_directory_urls: false
extra_css:
  - css/pygments.css
hooks:
  - tools/manual.py
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
  - codehilite:
      guess_lang: false
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Overview: index.md
  - Getting started: getting-started.md
  - Model files: models.md
  - Command line: cli.md
  - C API: c-api.md
  - Control: control.md
  - Python API: python-api.md
  - Scenarios: scenarios.md
  - Design studies (sweeps): sweeps.md
  - Firmware: firmware.md
  - FMU (FMI 2.0): fmu.md
  - URDF import: urdf.md
  - 3D view: view.md
  - MISRA C:2012: misra.md
  - Validation: validation.md
  - Performance: performance.md
  - The algorithm: algorithm.md
  - Security:
      - Limits and untrusted input: security.md
      - Threat model: threat-model.md
  - Project layout and caches: layout.md
