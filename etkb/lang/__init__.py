"""The trace language: AST, parser, printer, counting, tiers, linter, and the paper's tables."""
