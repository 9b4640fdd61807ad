"""Sub-commands of the ``fara`` CLI (one module each)."""
