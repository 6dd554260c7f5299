"""The world as the planners see it: occupancy grids, map files, generated maps, and the fields on them (EDT clearance, eq. 8 risk)."""
