"""``etkb lsp``: a language server for rule files (pygls on lsprotocol).

:mod:`etkb.lsp.features` answers each request from the library (the linter, the
printer, the engine) in the protocol's types; :mod:`etkb.lsp.server` wires those
answers to pygls. docs/editors.md says how to use it from an editor.
"""
