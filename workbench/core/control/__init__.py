"""Trajectory-tracking controllers behind one protocol, their fuzzy scheduler, PSO tuning and the tracking references."""
