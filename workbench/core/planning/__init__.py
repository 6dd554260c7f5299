"""Global and local planning: the planners, the one pipeline (plan -> smooth -> validate ->
measure), trajectory shaping (B-spline, speed profile, margins) and the path metrics."""
