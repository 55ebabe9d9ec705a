"""Google Research Football as a world: its observations read into homes, decisions carried out
with its actions (docs/football.md)."""
