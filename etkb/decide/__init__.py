"""Deciding with a knowledge base: learn on a miss, notice loops within an attack, say why."""
