"""Small helpers shared by the test modules (importable: pytest puts tests/ on the path)."""


def write(tmp_path, text, name="r.etr"):
    """Write a rule file (text or raw bytes) under ``tmp_path``; returns its path as str."""
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return str(path)
