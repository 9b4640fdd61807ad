"""Metrics of a run (eq 31 and the chattering, observer and timing figures), bags and plots."""
