"""Conformance kit for learners: :func:`check_learner`, in the manner of ``cfselectors.testing.check_selector``.

A learner passes when it honours what the training loop and the workers rely on (docs/design.md#learners):
shapes and dtypes of ``ask``, ``champion`` and ``center``; determinism for a seed; ``share()`` and
``full_share()`` regenerating exactly ``ask``'s candidates from the same generator, also from what the
previous share's ``draw_ahead`` drew, and leaving the generator exactly where ``ask`` leaves it (team
formation draws next); ``tell`` refusing a fitness of the wrong shape or with NaN in one line, and leaving
the state unchanged (an exploring learner, ``explores = True``, gives an :class:`~cceea.learners.Exploration`
of its rovers and is shown a synthetic :class:`~cceea.learners.Experience` of its episodes before each
``tell``, and must refuse a ``tell`` without one); the declared state (``state_arrays``, ``state_counters``)
being all ``state_dict`` holds, in the declared shapes and dtypes, values an ``.npz`` stores without pickle;
``load_state_dict`` continuing bit-identically, and refusing in one line, with the state unchanged, a state
of other shapes, another dtype, a missing or an unknown key.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from typing import Any

import numpy as np

from cceea.learners import LEARNERS, Experience, Exploration, Learner, LearnerError
from cceea.running.config import flatten
from domains.rover import policy_layout

__all__ = ["check_learner"]

N_ROVERS, N_GENES = 3, 7
#: an exploring learner's genomes are an MLP of the domain's policy layout: rows of 8 inputs (a sensor's row of
#: any width works; the learner reads it from the experience), 2 hidden units, episodes of 3 steps
N_INPUTS, N_HIDDEN, N_STEPS = 8, 2, 3


def _fail(label: str, what: str) -> None:
    raise AssertionError(f"learner {label}: {what}")


def _n_genes(cls: type[Learner]) -> int:
    return policy_layout(N_INPUTS, N_HIDDEN).length if cls.explores else N_GENES


def _build(cls: type[Learner], options: Mapping[str, Any], seed: int = 0, n_rovers: int = N_ROVERS) -> Learner:
    return cls(n_rovers, _n_genes(cls), seed=seed, init_sigma=1.0, **options)


def _experience(learner: Learner, fitness: np.ndarray, rng: np.random.Generator) -> Experience:
    """Synthetic episodes for an exploring learner: random sensor rows and actions, the fitness as rewards."""
    n_episodes = fitness.shape[1]
    shape = (n_episodes, N_STEPS, learner.n_rovers)
    to_go = rng.random(shape) if learner.exploration().step_credit else None
    return Experience(rng.random((*shape, N_INPUTS)), rng.uniform(-1, 1, (*shape, N_HIDDEN)),
                      rng.random((*shape, 2)), rng.random((*shape, 2)), fitness.T.copy(), to_go)


def _fitness(candidates: np.ndarray) -> np.ndarray:
    """A smooth test fitness: minus the squared distance to 0.5 in every gene."""
    return -((candidates - 0.5) ** 2).sum(axis=2)


def _npz_round_trip(label: str, state: Mapping[str, Any]) -> None:
    flat = flatten(state)
    for key, value in flat.items():
        if value is not None and not isinstance(value, int | float | str | bool | np.ndarray | np.generic):
            _fail(label, f"state_dict()[{key!r}] is a {type(value).__name__}: only numbers, strings and numpy "
                  "arrays go into an .npz without pickle")
    buf = io.BytesIO()
    np.savez(buf, **{k: np.asarray(v) for k, v in flat.items() if v is not None})
    buf.seek(0)
    with np.load(buf, allow_pickle=False) as z:
        z.files  # noqa: B018 - reading the index proves the archive needs no pickle


def _same_state(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    fa, fb = flatten(a), flatten(b)
    return fa.keys() == fb.keys() and all(np.array_equal(np.asarray(fa[k]), np.asarray(fb[k])) for k in fa)


def check_learner(learner: str | type[Learner], *, options: Mapping[str, Any] | None = None, seed: int = 0,
                  generations: int = 4) -> None:
    """Check that a learner (a registered name or a class) honours the contract; AssertionError naming the
    property otherwise. ``options`` are passed to every construction."""
    cls = LEARNERS[learner] if isinstance(learner, str) else learner
    label = cls.name or cls.__name__
    options = dict(options or {})
    a, b = _build(cls, options, seed), _build(cls, options, seed)
    n_genes = _n_genes(cls)
    m = a.n_candidates
    if not isinstance(m, int) or m < 1:
        _fail(label, f"n_candidates must be a positive int, got {m!r}")
    if np.shape(a.center()) != (N_ROVERS, n_genes):
        _fail(label, f"center() has shape {np.shape(a.center())}, expected {(N_ROVERS, n_genes)}")
    held, previous = None, None
    for g in range(generations):
        share, full = a.share(), a.full_share()
        if full.requires is not None:
            _fail(label, "full_share() must be self-contained (requires None)")
        r_ask, r_share, r_full, r_b = (np.random.default_rng([seed, g]) for _ in range(4))
        cand = a.ask(r_ask)
        if not (isinstance(cand, np.ndarray) and cand.dtype == np.float64 and cand.shape == (N_ROVERS, m, n_genes)):
            _fail(label, f"ask() must give float64 ({N_ROVERS}, {m}, {n_genes}), got {getattr(cand, 'dtype', None)} "
                  f"{np.shape(cand)}")
        if not np.all(np.isfinite(cand)):
            _fail(label, "ask() gave NaN or infinite genes")
        if not np.array_equal(cand, b.ask(r_b)):
            _fail(label, f"two learners of one seed asked different candidates at generation {g}")
        regen = share.regenerate(r_share, held if share.requires is not None else None)
        if not np.array_equal(regen, cand):
            _fail(label, f"share().regenerate gave other candidates than ask() at generation {g}")
        if not np.array_equal(full.regenerate(r_full, None), cand):
            _fail(label, f"full_share().regenerate gave other candidates than ask() at generation {g}")
        r_ahead = np.random.default_rng([seed, g])
        # an idle worker's draws ahead, from the share that made the candidates it holds
        ahead = previous.draw_ahead(r_ahead, held) if previous is not None else None
        if not np.array_equal(share.regenerate(r_ahead, held if share.requires is not None else None, ahead=ahead),
                              cand):
            _fail(label, f"share().regenerate(..., ahead=draw_ahead(...)) gave other candidates than ask() at "
                  f"generation {g}")
        nxt = r_ask.random(4)
        if not all(np.array_equal(nxt, r.random(4)) for r in (r_share, r_full, r_ahead)):
            _fail(label, "a share's regenerate leaves the generator elsewhere than ask() does (team formation "
                  "draws next)")
        fit = _fitness(cand)
        if np.shape(a.champion(cand, fit)) != (N_ROVERS, n_genes):
            _fail(label, f"champion() has shape {np.shape(a.champion(cand, fit))}")
        if cls.explores:
            how = a.exploration()
            if not (isinstance(how, Exploration) and np.shape(how.sigma) == (N_ROVERS, 2)):
                _fail(label, f"exploration() must give an Exploration with sigma ({N_ROVERS}, 2), got {how!r}")
            if g == 0:
                try:
                    a.tell(cand, fit, np.random.default_rng(0))
                except LearnerError:
                    pass
                else:
                    _fail(label, "an exploring learner's tell() accepted a fitness without the episodes' experience")
            episodes = _experience(a, fit, np.random.default_rng([seed, g, 2]))
            a.observe(episodes)
            b.observe(episodes)
        before = a.state_dict()
        for bad, why in ((fit[:, :-1] if m > 1 else fit[:1], "of the wrong shape"),
                         (np.where(np.arange(m) == 0, np.nan, fit), "holding NaN")):
            try:
                a.tell(cand, bad, np.random.default_rng(0))
            except LearnerError as exc:
                if "\n" in str(exc):
                    _fail(label, f"tell()'s error for a fitness {why} is not one line")
            else:
                _fail(label, f"tell() accepted a fitness {why}")
            if not _same_state(before, a.state_dict()):
                _fail(label, f"a refused tell() (fitness {why}) changed the state")
            if g == 0 and not np.array_equal(a.ask(np.random.default_rng([seed, g])), cand):
                _fail(label, "ask() after a refused tell() gave other candidates")
        a.tell(cand, fit, np.random.default_rng([seed, g, 1]))
        b.tell(cand, fit, np.random.default_rng([seed, g, 1]))
        held, previous = cand, share
    state = a.state_dict()
    _check_declared_state(label, a, state)
    _npz_round_trip(label, state)
    c = _build(cls, options, seed + 1)
    c.load_state_dict(state)
    if not np.array_equal(c.ask(np.random.default_rng(99)), a.ask(np.random.default_rng(99))):
        _fail(label, "a learner loaded from state_dict() asks other candidates than the original")
    _refuses(label, _build(cls, options, seed, n_rovers=N_ROVERS + 1), state, "the state of a learner with other "
             "shapes")
    fresh = _build(cls, options, seed + 1)
    for what, bad in _broken_states(a, state):
        _refuses(label, fresh, bad, what)


def _check_declared_state(label: str, learner: Learner, state: Mapping[str, Any]) -> None:
    """``state`` holds exactly the declared state, each array in its declared shape and dtype."""
    declared = ["learner", "generation", *learner.state_counters, *(x.name for x in learner.state_arrays)]
    if sorted(state) != sorted(declared):
        _fail(label, f"state_dict() holds {sorted(state)}, not the declared state {sorted(declared)}")
    for x in learner.state_arrays:
        arr = state[x.name]
        if not (isinstance(arr, np.ndarray) and arr.shape == learner.state_shape(x) and arr.dtype == x.dtype):
            _fail(label, f"state_dict()[{x.name!r}] is {getattr(arr, 'dtype', type(arr).__name__)} "
                  f"{np.shape(arr)}, declared {np.dtype(x.dtype)} {learner.state_shape(x)}")
        if arr is getattr(learner, x.name):
            _fail(label, f"state_dict()[{x.name!r}] is the learner's own array, not a copy")


def _broken_states(learner: Learner, state: Mapping[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """States ``load_state_dict`` must refuse: each missing a key, with an unknown key, with an array of another
    dtype or shape, with a negative counter."""
    out = [(f"a state without {k!r}", {j: v for j, v in state.items() if j != k}) for k in state]
    out.append(("a state with an unknown key", {**state, "unknown": 1}))
    for x in learner.state_arrays:
        arr = state[x.name]
        other = np.int32 if np.dtype(x.dtype) != np.int32 else np.float64
        out.append((f"{x.name} of dtype {np.dtype(other)}", {**state, x.name: arr.astype(other)}))
        out.append((f"{x.name} of another shape", {**state, x.name: np.concatenate([arr, arr[:1]])}))
    out += [(f"a negative {k}", {**state, k: -1}) for k in ("generation", *learner.state_counters)]
    return out


def _refuses(label: str, learner: Learner, state: Mapping[str, Any], what: str) -> None:
    """``learner.load_state_dict(state)`` raises a one-line LearnerError and changes nothing."""
    before = learner.state_dict()
    try:
        learner.load_state_dict(state)
    except LearnerError as exc:
        if "\n" in str(exc):
            _fail(label, f"load_state_dict's error for {what} is not one line")
    else:
        _fail(label, f"load_state_dict accepted {what}")
    if not _same_state(before, learner.state_dict()):
        _fail(label, f"a refused load_state_dict ({what}) changed the state")
