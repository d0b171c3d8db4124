# make docs: the documentation site (mkdocs build --strict: every warning is an error)
site_name: slungload-codegen
docs_dir: docs
site_dir: site
theme:
  name: material
nav:
  - Home: index.md
  - The command line: cli.md
  - Using it from Python: python.md
  - Robustness: robustness.md
  - The generated C: c.md
  - Errors: errors.md
  - How it is built: building.md
  - Architecture: ARCHITECTURE.md
  - Tests: tests.md
  - Speed: speed.md
  - The math: math.md
  - API reference: api.md
not_in_nav: |
  study/*.md
markdown_extensions:
  - tables
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 3
            merge_init_into_class: true
