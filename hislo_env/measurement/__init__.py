"""Measurement stage: what the simulated sensors say, in ISO 2631 terms."""
