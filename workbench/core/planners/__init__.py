"""Global planners behind one protocol: plan(problem, config, rng) -> PlanResult."""
