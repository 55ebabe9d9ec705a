"""The rule studio (``etkb studio``): a local page with a rule file in an editor that
talks to ``etkb lsp``, the field drawn beside it, and the engine's decision for the
situation clicked on it, decided from the text as edited.

:mod:`.decide` answers the page's decide requests, :mod:`.relay` carries the editor's
language-server messages to a real ``etkb lsp`` process, :mod:`.server` serves both
and the page on 127.0.0.1. The editor (CodeMirror 6 and its LSP client) is bundled
from npm at build time into ``static/`` (``make studio``); it is not in the repository.
"""
