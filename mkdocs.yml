# The API reference: `make docs` builds it from the docstrings into site/ (warnings are errors).
site_name: Taskstack
site_description: Strictly hierarchical robot task specifications solved as one weighted LP.
docs_dir: docs
site_dir: site
strict: true
theme:
  name: readthedocs
nav:
  - Home: index.md
  - Task stacks: STACK.md
  - Architecture: ARCHITECTURE.md
  - Benchmarks: BENCHMARKS.md
  - Sweeps: SWEEPS.md
  - Hosting: DEPLOY.md
  - API reference:
      - taskstack: api/taskstack.md
      - taskstack.stack: api/stack.md
      - taskstack.integrations.mink: api/mink.md
      - taskstack.integrations.pink: api/pink.md
      - Tolerances and limits: api/limits.md
hooks:
  - docs/hooks/sphinx_roles.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 3
markdown_extensions:
  - admonition
  - toc:
      permalink: true
