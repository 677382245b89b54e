"""Small configs shared by several test files."""

#: A run of a few milliseconds a generation: for tests of files, processes and locks, not of learning.
TINY = {
    "name": "tiny",
    "generations": 4,
    "checkpoint_every": 2,
    "domain": {"rovers": 4, "pois": 4, "types": 2, "coupling": 2, "world_size": 12, "steps": 8},
    "learner": {"ga": {"pop_size": 4}},
    "evaluation": {"eval_every": 2, "test_worlds": 2},
}

#: A few generations of either the GA or pg with D++ (``learner.name`` left to the test): for tests that a
#: domain option reaches a run, whose progress then differs from the default's.
TINY_DPP = {
    "name": "tiny_dpp",
    "generations": 3,
    "domain": {"rovers": 4, "pois": 5, "types": 2, "coupling": 2, "world_size": 12, "steps": 8},
    "policy": {"hidden": 3},
    "learner": {"ga": {"pop_size": 4}, "pg": {"episodes_per_update": 4}},
    "evaluation": {"eval_every": 1, "test_worlds": 2},
    "reward": {"shaping": "dpp", "selector": "uniform"},
}
