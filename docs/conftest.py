"""Doctests of the docs: the tutorial's blocks run in a folder of their own."""

# tests/test_docs_tutorial.py runs the tutorial's shell steps first and then its
# Python block in the same folder; collected alone, that block would find no
# knowledge base.
collect_ignore = ["tutorial.md"]
