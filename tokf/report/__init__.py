"""Figures, tables and animations from finished runs."""
