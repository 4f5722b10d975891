"""Fuzzy inference toolkit shared by planners and controllers (batch first)."""
