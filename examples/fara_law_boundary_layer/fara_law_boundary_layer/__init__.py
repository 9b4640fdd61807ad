"""Boundary-layer sliding-mode control, a law of the fara suite (see ``blsmc``)."""
