# Use in a pipeline's .pre-commit-config.yaml:
#   - repo: <this repository>
#     rev: <tag>
#     hooks:
#       - id: vrtool-lint
- id: vrtool-lint
  name: vrtool lint
  description: Lint V-Ray .vrscene files (syntax, schema, references, settings, cameras, geometry).
  entry: vrtool lint
  language: python
  files: \.vrscene$
  require_serial: false
- id: vrtool-fmt
  name: vrtool fmt
  description: Check that .vrscene files are canonically formatted.
  entry: vrtool fmt --check
  language: python
  files: \.vrscene$
