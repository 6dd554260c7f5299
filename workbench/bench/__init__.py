"""Experiment sweeps, tables and plots."""
