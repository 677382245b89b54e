"""cceea.loop.streams: a stream's generator gives numpy's SeedSequence numbers bit for bit."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from cceea.loop.streams import Stream, entropy_words, generator, pcg64_state_words, seed_sequence


def _cases(n: int):
    rng = np.random.default_rng(2026)
    for t in range(n):
        # small seeds and keys (a run's), and seeds and keys of several 32-bit words
        seed = int(rng.integers(0, 2**40)) if t % 3 else int(rng.integers(0, 1000))
        high = 2**70 if t % 11 == 0 else 2**33 if t % 7 == 0 else 100_000
        key = tuple(int(x) for x in rng.integers(0, min(high, 2**63 - 1), int(rng.integers(0, 4))))
        if t % 11 == 0 and key:
            key = (key[0] * 2**40, *key[1:])  # beyond int64
        yield seed, key


def test_state_words_are_numpys_seed_sequence_state():
    for seed, key in _cases(3000):
        expected = np.random.SeedSequence(seed, spawn_key=key).generate_state(4, np.uint64)
        entropy = entropy_words(seed, key)
        assert np.array_equal(pcg64_state_words(entropy), expected), (seed, key)
        assert np.array_equal(pcg64_state_words.py_func(entropy), expected), (seed, key)


@pytest.mark.parametrize("key", [(), (0,), (5,), (5, 7), (2**31, 0), (2**32, 1), (1, 2, 3), (4, 5, 6, 7)])
@pytest.mark.parametrize("seed", [0, 1, 99, 2**32 - 1, 2**32, 2**45 + 3])
def test_generator_gives_the_seed_sequences_numbers(seed, key):
    for stream in (Stream.INIT, Stream.EXPLORE):
        ours = generator(seed, stream, *key)
        numpys = np.random.default_rng(seed_sequence(seed, stream, *key))
        assert np.array_equal(ours.standard_normal(257), numpys.standard_normal(257))
        assert np.array_equal(ours.integers(0, 10**9, 31), numpys.integers(0, 10**9, 31))
        assert ours.bit_generator.state == numpys.bit_generator.state


def test_a_streams_generator_pickles_and_resumes_where_it_was():
    g = generator(3, Stream.EXPLORE, 5, 7)
    g.standard_normal(11)
    copy = pickle.loads(pickle.dumps(g))
    assert np.array_equal(copy.standard_normal(50), g.standard_normal(50))


def test_a_negative_seed_or_key_is_refused_as_numpy_refuses_it():
    with pytest.raises(ValueError, match="non-negative"):
        generator(-1, Stream.INIT)
    with pytest.raises(ValueError, match="non-negative"):
        generator(0, Stream.TEAM, 3, -2)
    with pytest.raises(ValueError):
        np.random.SeedSequence(-1)
    with pytest.raises(TypeError, match="seed: expected a non-negative integer"):
        generator(np.random.SeedSequence(5), Stream.INIT)
