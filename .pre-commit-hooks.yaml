# Use in a pipeline's .pre-commit-config.yaml:
#   - repo: <this repository>
#     rev: <tag>
#     hooks:
#       - id: vrtool-lint
#       - id: vrtool-fmt     # rewrites the files it formats, as ruff-format does
- id: vrtool-lint
  name: vrtool lint
  description: Lint V-Ray .vrscene files (syntax, schema, references, settings, cameras, geometry).
  entry: vrtool lint
  language: python
  files: \.vrscene$
  require_serial: false
- id: vrtool-fmt
  name: vrtool fmt
  description: Format .vrscene files canonically (rewrites them; pre-commit then shows what changed).
  entry: vrtool fmt --in-place
  language: python
  files: \.vrscene$
  require_serial: false
