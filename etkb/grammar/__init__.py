"""The trace-language grammar files, shipped inside the etkb package."""
