"""pymunk world, robot, movers, episodes in sim time."""
