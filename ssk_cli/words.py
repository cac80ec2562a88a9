"""Plain words for messages and pictures (no imports: the CLI uses it at start-up)."""

from __future__ import annotations


def plural(n: int, word: str, many: str | None = None) -> str:
    """'1 layer', '3 layers', '1,200 points' (``many`` for irregular plurals)."""
    return f"{n:,} {word if n == 1 else (many or word + 's')}"
