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
