# The API reference, generated from the docstrings by mkdocstrings: `make docs` builds it into
# site/ (tests/test_docs.py builds it with --strict: no warnings, every public module on a page).
site_name: tailsitter API reference
site_description: MuJoCo tail-sitter aircraft environments, baseline controllers and viewers
docs_dir: docs/api
site_dir: site
strict: true
theme:
  name: mkdocs
  navigation_depth: 3
nav:
  - Overview: index.md
  - Environments: envs.md
  - Tasks: tasks.md
  - Physics: physics.md
  - Wind: wind.md
  - Viewers: viewers.md
  - Controllers: controllers.md
  - Stable-baselines3: sb3.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          options:
            docstring_style: google
            # the project's docstrings group parameters ("width, height [pixels]: ...") and give
            # units in the names: not griffe's one-name-per-line Google style, so its per-parameter
            # style warnings are off; every other warning (a module that does not load, a broken
            # reference, a missing page) fails the build
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
              warnings: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            show_if_no_docstring: false
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
