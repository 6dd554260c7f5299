"""Trajectory-tracking controllers behind one protocol."""
