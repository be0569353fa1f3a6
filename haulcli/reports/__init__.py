"""Figures and reports made from analyze's outputs."""
