# The documentation as a site: `mkdocs build --strict` (tests/docs/test_docs_site.py builds
# it on every test run). The pages are docs/*.md, read as they are on a forge; the API
# reference (docs/api.md) is generated from the docstrings by mkdocstrings.
site_name: etkb
site_description: Eligibility-trace navigation knowledge bases for soccer robots
docs_dir: docs
exclude_docs: |
  tools/
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - A session from Python: python-session.md
  - Architecture: architecture.md
  - The trace language: language.md
  - Rule files in an editor: editors.md
  - The rule studio: studio.md
  - How the paper maps onto the code: paper-map.md
  - Stages:
      - Learning: learning.md
      - The comparison with Tables 2-17: reproduction.md
      - What the paper's tables get wrong: paper-findings.md
      - The knowledge base: knowledge-base.md
      - Mapping positions to place homes: mapping.md
      - The match: match.md
      - The real simulator, rcssserver: rcss.md
      - Google Research Football: football.md
      - Navigation that beats the straight line: navigation.md
      - The levers: levers.md
  - Results: results.md
  - Benchmarks: benchmarks.md
  - Files: files.md
  - API reference: api.md
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_source: false
            members_order: source
            show_root_heading: true
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
