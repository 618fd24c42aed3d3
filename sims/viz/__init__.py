"""Figures: renderer, video and plots (matplotlib, Agg)."""
