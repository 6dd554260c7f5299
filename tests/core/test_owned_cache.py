"""Checkers cached per grid / per fields go when their grid or fields go (an edited map
must not leave its checkers, and their native fcl objects, behind)."""

import gc
import weakref

from workbench.config import Config
from workbench.core.footprint import checker_for
from workbench.core.maps.fields import static_fields
from workbench.core.maps.mapgen import random_density_map
from workbench.core.validity import validity_checker


def test_checkers_are_reused_while_their_map_lives_and_freed_with_it():
    cfg = Config()
    alive = []
    for seed in range(3):
        grid = random_density_map(0.2, seed=seed, size_m=(10.0, 10.0), start_xy=(1.0, 1.0), goal_xy=(8.0, 8.0))
        fields = static_fields(grid, cfg)
        checker = validity_checker(fields, cfg.robot)
        footprint = checker_for(grid, cfg.robot)
        assert validity_checker(fields, cfg.robot) is checker and checker_for(grid, cfg.robot) is footprint
        alive += [weakref.ref(grid), weakref.ref(fields), weakref.ref(checker), weakref.ref(footprint)]
        del grid, fields, checker, footprint
    gc.collect()
    assert [ref() for ref in alive] == [None] * len(alive)
