"""The paper's stages as reproducible runs, the pipeline that chains them, and its report."""
