"""The knowledge base: rules in SQLite with where each came from; never imports the engine."""
