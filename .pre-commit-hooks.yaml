# pre-commit hooks for etkb rule files. In a project's .pre-commit-config.yaml:
#
#   - repo: <this repository>
#     rev: <a tag>
#     hooks:
#       - id: etkb-lint
#       - id: etkb-fmt
#
# Offline, or with etkb already installed, the same hooks run as `repo: local` with
# `language: system` (docs/editors.md).
- id: etkb-lint
  name: etkb lint
  description: Check rule files (.etr) for the linter's errors and warnings.
  entry: etkb lint
  language: python
  files: \.etr$
  require_serial: false
- id: etkb-fmt
  name: etkb fmt
  description: Rewrite rule files (.etr) in canonical form.
  entry: etkb fmt
  language: python
  files: \.etr$
