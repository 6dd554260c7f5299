"""The world as the planners see it: occupancy grids, map files, generated maps, reachability, and the fields on them (EDT clearance, eq. 8 risk)."""
