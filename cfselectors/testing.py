"""Conformance kit for selectors, in the manner of PettingZoo's ``api_test``.

``check_selector(name_or_factory)`` exercises a selector the way the framework uses it and raises an
AssertionError whose message names the property that failed::

    from cfselectors.testing import check_selector
    check_selector("dmcs")                  # a registered name
    check_selector(MySelector)              # a Selector subclass (need not be registered)
    check_selector(lambda types, k, **kw: MySelector(types, k, **kw))

A factory is called as ``factory(rover_types, n_types, seed=..., type_distribution=...)``. The checks
are deterministic (fixed generators), so a selector passes or fails the same way every time.
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .base import Option, OptionError, PartnerDraws, Selector
from .registry import make_selector, selector_class

__all__ = ["check_selector", "TEAMS"]

#: The teams every selector is checked on: (rover_types, n_types). They cover several types with
#: repeats, a type absent from the team, a single type and a single rover.
TEAMS: tuple[tuple[tuple[int, ...], int], ...] = (
    ((0, 1, 2, 0, 1, 2), 3),
    ((0, 2, 2, 0), 4),
    ((1, 1, 0), 2),
    ((0, 0), 1),
    ((1,), 2),
)

Factory = Callable[..., Selector]


class _Check:
    """Collects the label of the selector under test and raises AssertionErrors naming the property."""

    def __init__(self, label: str):
        self.label = label
        self.prop = ""

    def fail(self, detail: str) -> None:
        raise AssertionError(f"check_selector({self.label}): {self.prop}: {detail}")

    def expect(self, ok: bool, detail: str) -> None:
        if not ok:
            self.fail(detail)

    def raises(self, exc: type[BaseException], fn: Callable[[], Any], what: str) -> BaseException:
        try:
            fn()
        except exc as err:
            self.expect("\n" not in str(err), f"{what}: the {exc.__name__} message must be one line, got {err}")
            return err
        except Exception as err:  # the wrong kind of error
            self.fail(f"{what}: expected {exc.__name__}, got {type(err).__name__}: {err}")
        self.fail(f"{what}: expected {exc.__name__}, nothing was raised")
        raise AssertionError  # unreachable; keeps type checkers content


def _plain(value: Any) -> bool:
    """YAML-safe plain Python: None, bool, int, float, str, or lists/dicts of them."""
    if value is None or isinstance(value, bool | int | str):
        return True
    if isinstance(value, float):
        return True
    if isinstance(value, list):
        return all(_plain(v) for v in value)
    if isinstance(value, dict):
        return all(isinstance(k, str) and _plain(v) for k, v in value.items())
    return False


def _state_values_ok(value: Any) -> bool:
    """A state_dict holds python scalars, strings, None, numpy arrays/scalars and containers of them."""
    if value is None or isinstance(value, bool | int | float | str | np.ndarray | np.generic):
        return True
    if isinstance(value, list | tuple):
        return all(_state_values_ok(v) for v in value)
    if isinstance(value, dict):
        return all(_state_values_ok(v) for v in value.values())
    return False


def _feedback(rng: np.random.Generator, n: int, k: int) -> tuple[np.ndarray, np.ndarray, PartnerDraws]:
    """One generation's feedback as the evaluation map sends it: 4 evaluations per rover of 2-partner draws,
    each with a random successful prefix (0, 1 or 2 partners), and the per-type counts of those draws."""
    partners = rng.integers(0, k, size=(4, n, 2))
    credited = np.arange(2) < rng.integers(0, 3, size=(4, n, 1))
    draws = PartnerDraws(partners, credited)
    successes, trials = draws.counts(k)
    return successes, trials, draws


def _mismatched(feedback: tuple[np.ndarray, np.ndarray, PartnerDraws]) -> tuple:
    """The feedback with one more trial than its draws hold."""
    s, t, draws = feedback
    t = t.copy()
    t[0, 0] += 1
    return s, t, draws


def _need(rng: np.random.Generator, k: int) -> np.ndarray:
    return rng.integers(0, 3, size=(4, k))


def _update(sel: Selector, feedback: tuple[np.ndarray, np.ndarray, PartnerDraws]) -> None:
    """`update` as the engine calls it: with the draws only for a selector that `needs_draws`."""
    s, t, draws = feedback
    if sel.needs_draws:
        sel.update(s, t, draws=draws)
    else:
        sel.update(s, t)


def _drive(sel: Selector, rng: np.random.Generator, generations: int) -> None:
    """Run `generations` generations of begin_generation + update with random but valid inputs."""
    for _ in range(generations):
        sel.begin_generation(_need(rng, sel.n_types))
        _update(sel, _feedback(rng, sel.n_rovers, sel.n_types))


def _resolve_factory(selector: str | type[Selector] | Factory, options: Mapping[str, Any]
                     ) -> tuple[str, Factory, type[Selector] | None]:
    if isinstance(selector, str):
        selector_class(selector)  # OptionError for an unknown name: a usage error, not a failed property

        def factory(types, k, **kw):
            return make_selector(selector, types, k, **kw, **options)

        return repr(selector), factory, None
    if isinstance(selector, type) and issubclass(selector, Selector):
        cls = selector

        def factory(types, k, **kw):
            return cls(types, k, **kw, **options)

        return selector.__qualname__, factory, cls
    if callable(selector):
        return getattr(selector, "__qualname__", repr(selector)), selector, None
    raise TypeError(f"check_selector: expected a selector name, a Selector subclass or a factory, got {selector!r}")


def check_selector(selector: str | type[Selector] | Factory, *, options: Mapping[str, Any] | None = None,
                   seed: int = 0, draws: int = 1500, tolerance: float = 0.05) -> None:
    """Check that a selector honours the contract the framework relies on; AssertionError otherwise.

    `selector` is a registered name, a `Selector` subclass or a factory; `options` are passed to
    every construction (e.g. ``{"estimate": "mean"}``). Checked, on each team of `TEAMS`: construction
    and attributes; the declared options (each default passes its own check, they resolve from their
    defaults to plain YAML-safe values, resolving is idempotent, inactive options are declared ones);
    draw shapes, dtypes and ranges for n = 0..3 and one-line errors for a bad n or rover; `uses_rng`
    (a proposer that says False must give the same draws with any generator, or None, and leave the
    generator untouched); the snapshot (it has the proposer contract, pickles, gives exactly the
    selector's draws for the same generator state, and is unchanged by later updates); determinism for
    a seed, an int or a `numpy.random.SeedSequence`; `update` and `begin_generation` with valid input,
    one-line ValueErrors for bad shapes and `successes > trials`, leaving the state unchanged;
    `posterior_means` (shape, finite, non-negative, rows summing to 1, `posterior_mean(i)` its row);
    `state_dict` / `load_state_dict` (plain values, pickles, same draws and means after loading,
    refuses another team shape or kind); the selector itself pickles. On the first team, after a few
    generations of feedback: `sample_team` rows, `sample(i)` and `posterior_means` describe the same
    distribution (frequencies over `draws` calls agree within `tolerance`).
    """
    options = dict(options or {})
    label, factory, cls = _resolve_factory(selector, options)
    c = _Check(label)
    for index, (types, k) in enumerate(TEAMS):
        types_arr = np.array(types, dtype=np.int64)
        c.label = f"{label}, team {list(types)} over {k} types"
        _check_team(c, factory, cls, types_arr, k, seed, options)
        if index == 0:
            _check_distribution(c, factory, types_arr, k, seed, draws, tolerance)


def _build(c: _Check, factory: Factory, types: np.ndarray, k: int, seed: Any) -> Selector:
    try:
        sel = factory(types, k, seed=seed, type_distribution=np.full(k, 1.0 / k))
    except Exception as err:
        c.fail(f"construction raised {type(err).__name__}: {err}")
    c.expect(isinstance(sel, Selector), f"the factory must return a cfselectors.Selector, got {type(sel).__name__}")
    # The loop shows every selector its generation's world before drawing; so does the kit.
    sel.begin_generation(_need(np.random.default_rng(1), k))
    snap = sel.snapshot()
    c.expect(bool(getattr(snap, "exhaustive", False)) == type(sel).exhaustive,
             f"the snapshot's exhaustive mark {getattr(snap, 'exhaustive', False)} differs from the class's "
             f"exhaustive = {type(sel).exhaustive} (set only the class attribute)")
    return sel


def _check_team(c: _Check, factory: Factory, cls: type[Selector] | None, types: np.ndarray, k: int, seed: int,
                options: Mapping[str, Any]) -> None:
    n_rovers = len(types)
    if cls is not None:  # a class's declarations are checked before it is built
        _check_options(c, cls, n_rovers, k, options)
    c.prop = "construction"
    sel = _build(c, factory, types, k, seed)
    c.expect(sel.n_rovers == n_rovers and sel.n_types == k, f"n_rovers, n_types = {sel.n_rovers}, {sel.n_types}")
    c.expect(np.array_equal(sel.rover_types, types), f"rover_types {sel.rover_types} != {types}")
    c.expect(sel.generation == 0, f"generation starts at {sel.generation}, not 0")
    c.expect(isinstance(sel.name, str) and sel.name != "", "name must be a non-empty string")

    if cls is None:
        _check_options(c, type(sel), n_rovers, k, options)
    _check_draws(c, sel, k)
    _check_snapshot(c, factory, types, k, seed)
    _check_learning(c, factory, types, k, seed)


def _check_options(c: _Check, cls: type[Selector], n_rovers: int, k: int, options: Mapping[str, Any]) -> None:
    c.prop = "declared options"
    declared = cls.options
    c.expect(isinstance(declared, Mapping), f"{cls.__qualname__}.options must be a mapping of Option")
    for name, opt in declared.items():
        c.expect(isinstance(opt, Option) and opt.name == name, f"options[{name!r}] must be Option({name!r}, ...)")
        c.expect(isinstance(opt.doc, str) and opt.doc.strip() != "" and "\n" not in opt.doc,
                 f"option {name!r} needs a one-line doc")
        try:
            checked = opt.check(name, opt.default, n_rovers, k)
        except OptionError as err:
            c.fail(f"the default of {name!r} fails its own check: {err}")
        c.expect(checked == opt.default, f"the default of {name!r} is not normalised: {opt.default!r} -> {checked!r}")
    try:
        defaults = cls.resolve_options({}, n_rovers=n_rovers, n_types=k)
        resolved = cls.resolve_options(options, n_rovers=n_rovers, n_types=k)
        again = cls.resolve_options(resolved, n_rovers=n_rovers, n_types=k)
    except OptionError as err:
        c.fail(f"resolving raised OptionError: {err}")
    c.expect(list(defaults) == list(declared),
             f"resolve_options({{}}) gives {list(defaults)}, declared {list(declared)}")
    c.expect(defaults == {n: o.default for n, o in declared.items()}, "resolve_options({}) must give the defaults")
    c.expect(_plain(resolved), f"resolved options must be plain YAML-safe values, got {resolved!r}")
    c.expect(again == resolved, f"resolving is not idempotent: {resolved!r} -> {again!r}")
    inactive = cls.inactive_options(resolved)
    c.expect(isinstance(inactive, list) and set(inactive) <= set(declared),
             f"inactive_options must list declared options, got {inactive!r}")
    err = c.raises(OptionError, lambda: cls.resolve_options({"no_such_option_xyz": 1}, n_rovers=n_rovers,
                                                            n_types=k), "an unknown option")
    c.expect(str(err).startswith("no_such_option_xyz:"), f"the message must start with the option name: {err}")


def _check_draw_values(c: _Check, draws: Any, shape: tuple[int, ...], k: int, what: str) -> None:
    c.expect(isinstance(draws, np.ndarray), f"{what} must return a numpy array, got {type(draws).__name__}")
    c.expect(draws.shape == shape, f"{what} has shape {draws.shape}, expected {shape}")
    c.expect(draws.dtype == np.int64, f"{what} has dtype {draws.dtype}, expected int64")
    if draws.size and (draws.min() < 0 or draws.max() >= k):
        c.fail(f"{what} holds types {draws.min()}..{draws.max()}, outside 0..{k - 1}")


def _check_draws(c: _Check, sel: Selector, k: int) -> None:
    c.prop = "draw shapes"
    rng = np.random.default_rng(1)
    for n in range(4):
        _check_draw_values(c, sel.sample_team(n, rng), (sel.n_rovers, n), k, f"sample_team({n}, rng)")
        for i in range(sel.n_rovers):
            _check_draw_values(c, sel.sample(i, n, rng), (n,), k, f"sample({i}, {n}, rng)")
    c.raises(ValueError, lambda: sel.sample_team(-1, rng), "sample_team(-1, rng)")
    c.raises(ValueError, lambda: sel.sample(0, -1, rng), "sample(0, -1, rng)")
    c.raises(IndexError, lambda: sel.sample(sel.n_rovers, 1, rng), f"sample({sel.n_rovers}, 1, rng)")

    c.prop = "uses_rng"
    c.expect(isinstance(sel.uses_rng, bool), f"uses_rng must be a bool, got {sel.uses_rng!r}")
    snap = sel.snapshot()
    c.expect(snap.uses_rng == sel.uses_rng, "the selector and its snapshot disagree on uses_rng")
    if not snap.uses_rng:
        g = np.random.default_rng(2)
        before = g.bit_generator.state
        first = snap.sample_team(3, g)
        c.expect(g.bit_generator.state == before, "uses_rng is False but sample_team advanced the generator")
        c.expect(np.array_equal(first, snap.sample_team(3, None)), "uses_rng is False but rng=None draws differ")
        c.expect(np.array_equal(first, snap.sample_team(3, np.random.default_rng(3))),
                 "uses_rng is False but another generator gives other draws")
        c.expect(np.array_equal(snap.sample(0, 3, None), first[0]), "uses_rng is False but sample(0, 3, None) "
                                                                     "differs from row 0 of sample_team")


def _same_draws(a: Any, b: Any, seed: int) -> bool:
    """Same sample_team and sample draws from generators in the same state."""
    ga, gb = np.random.default_rng(seed), np.random.default_rng(seed)
    if not np.array_equal(a.sample_team(2, ga), b.sample_team(2, gb)):
        return False
    return all(np.array_equal(a.sample(i, 3, ga), b.sample(i, 3, gb)) for i in range(a.n_rovers))


def _check_snapshot(c: _Check, factory: Factory, types: np.ndarray, k: int, seed: int) -> None:
    c.prop = "snapshot"
    sel = _build(c, factory, types, k, seed)
    _drive(sel, np.random.default_rng(4), 2)
    snap = sel.snapshot()
    for attr in ("n_rovers", "n_types", "uses_rng", "sample", "sample_team"):
        c.expect(hasattr(snap, attr), f"the snapshot lacks {attr!r} (the PartnerProposer contract)")
    c.expect((snap.n_rovers, snap.n_types) == (sel.n_rovers, sel.n_types), "the snapshot's team shape differs")
    try:
        copy = pickle.loads(pickle.dumps(snap))
    except Exception as err:
        c.fail(f"the snapshot does not pickle: {type(err).__name__}: {err}")
    c.expect(_same_draws(snap, sel, 5), "the snapshot's draws differ from the selector's for the same generator")
    c.expect(_same_draws(copy, sel, 5), "the unpickled snapshot's draws differ from the selector's")

    c.prop = "snapshot is read-only"
    frozen = pickle.loads(pickle.dumps(snap))
    _drive(sel, np.random.default_rng(6), 3)
    c.expect(_same_draws(snap, frozen, 7), "a snapshot's draws changed after later begin_generation/update calls")

    c.prop = "selector pickles"
    try:
        clone = pickle.loads(pickle.dumps(sel))
    except Exception as err:
        c.fail(f"the selector does not pickle: {type(err).__name__}: {err}")
    c.expect(_same_draws(clone, sel, 8), "the unpickled selector draws differently")

    c.prop = "determinism"
    for s in (seed, np.random.SeedSequence(seed, spawn_key=(3,))):
        a, b = _build(c, factory, types, k, s), _build(c, factory, types, k, s)
        _drive(a, np.random.default_rng(9), 3)
        _drive(b, np.random.default_rng(9), 3)
        c.expect(_same_draws(a, b, 10), f"two selectors with seed {s!r} and the same inputs draw differently")
        c.expect(np.array_equal(a.posterior_means(), b.posterior_means()),
                 f"two selectors with seed {s!r} and the same inputs have different posterior_means")


def _check_means(c: _Check, sel: Selector) -> None:
    c.prop = "posterior_means"
    means = sel.posterior_means()
    shape = (sel.n_rovers, sel.n_types)
    c.expect(isinstance(means, np.ndarray) and means.shape == shape,
             f"posterior_means() must be an array of shape {shape}, got {getattr(means, 'shape', means)}")
    c.expect(bool(np.all(np.isfinite(means)) and np.all(means >= 0)), "posterior_means() must be finite and >= 0")
    c.expect(bool(np.allclose(means.sum(axis=1), 1.0, rtol=0, atol=1e-9)),
             f"posterior_means() rows must sum to 1, got {means.sum(axis=1).tolist()}")
    for i in range(sel.n_rovers):
        c.expect(np.array_equal(sel.posterior_mean(i), means[i]), f"posterior_mean({i}) is not row {i}")
    c.raises(IndexError, lambda: sel.posterior_mean(sel.n_rovers), f"posterior_mean({sel.n_rovers})")


def _check_learning(c: _Check, factory: Factory, types: np.ndarray, k: int, seed: int) -> None:
    n = len(types)
    sel = _build(c, factory, types, k, seed)
    _check_means(c, sel)

    c.prop = "update"
    rng = np.random.default_rng(11)
    for g in range(1, 4):
        sel.begin_generation(_need(rng, k))
        _update(sel, _feedback(rng, n, k))
        c.expect(sel.generation == g, f"generation is {sel.generation} after {g} updates")
    _check_means(c, sel)
    c.prop = "update"
    means, state = sel.posterior_means(), pickle.dumps(sel.state_dict())
    ones = np.ones((n, k))
    bad = [
        ("successes of shape (N, K+1)", lambda: sel.update(np.ones((n, k + 1)), np.ones((n, k + 1)))),
        ("trials of shape (N+1, K)", lambda: sel.update(ones, np.ones((n + 1, k)))),
        ("successes > trials", lambda: sel.update(2 * ones, ones)),
        ("negative trials", lambda: sel.update(0 * ones, -ones)),
        ("non-finite successes", lambda: sel.update(np.full((n, k), np.nan), ones)),
    ]
    if sel.needs_draws:  # the engine sends draws to these selectors only
        bad += [
            ("draws that are not a PartnerDraws", lambda: sel.update(*_feedback(rng, n, k)[:2], draws=[[0, 1]])),
            ("draws whose counts are not successes and trials",
             lambda: sel.update(*_mismatched(_feedback(rng, n, k)))),
            ("no draws (needs_draws is True)", lambda: sel.update(*_feedback(rng, n, k)[:2])),
        ]
    for what, call in bad:
        c.raises(ValueError, call, f"update with {what}")
    c.expect(sel.generation == 3 and np.array_equal(sel.posterior_means(), means),
             "a rejected update changed the selector")
    c.expect(pickle.dumps(sel.state_dict()) == state, "a rejected update changed state_dict()")

    c.prop = "begin_generation"
    c.raises(ValueError, lambda: sel.begin_generation(np.ones((3, k + 1), dtype=np.int64)),
             "begin_generation with poi_need of shape (P, K+1)")
    c.raises(ValueError, lambda: sel.begin_generation(-np.ones((3, k), dtype=np.int64)),
             "begin_generation with a negative poi_need")
    sel.begin_generation(np.zeros((0, k), dtype=np.int64))  # a world without POIs is valid input

    c.prop = "state_dict round trip"
    state = sel.state_dict()
    c.expect(isinstance(state, dict) and _state_values_ok(state),
             "state_dict() must be a dict of plain python / numpy values")
    try:
        state = pickle.loads(pickle.dumps(state))
    except Exception as err:
        c.fail(f"state_dict() does not pickle: {type(err).__name__}: {err}")
    fresh = _build(c, factory, types, k, seed)
    fresh.load_state_dict(state)
    c.expect(fresh.generation == sel.generation, "load_state_dict did not restore generation")
    c.expect(np.array_equal(fresh.posterior_means(), sel.posterior_means()),
             "posterior_means differ after load_state_dict")
    c.expect(_same_draws(fresh, sel, 12), "draws differ after load_state_dict")
    rng_a, rng_b = np.random.default_rng(13), np.random.default_rng(13)
    _drive(fresh, rng_a, 2)
    _drive(sel, rng_b, 2)
    c.expect(_same_draws(fresh, sel, 14), "a loaded selector and the original diverge after further updates")
    if n > 1:
        other = _build(c, factory, types[:-1], k, seed)
        c.raises(ValueError, lambda: other.load_state_dict(state), "load_state_dict of another team shape")
    c.raises(ValueError, lambda: fresh.load_state_dict({**state, "selector": sel.name + "_other"}),
             "load_state_dict of another selector's state")


def _check_distribution(c: _Check, factory: Factory, types: np.ndarray, k: int, seed: int, draws: int,
                        tolerance: float) -> None:
    c.prop = "sample_team rows follow sample and posterior_means"
    sel = _build(c, factory, types, k, seed)
    _drive(sel, np.random.default_rng(15), 4)
    n = len(types)
    rng = np.random.default_rng(16)
    team = np.zeros((n, k))
    single = np.zeros((n, k))
    # many small draws: a selector may draw one distribution per call (dmcs draws p per call)
    for _ in range(draws):
        for i, row in enumerate(sel.sample_team(2, rng)):
            team[i] += np.bincount(row, minlength=k)
        for i in range(n):
            single[i] += np.bincount(sel.sample(i, 2, rng), minlength=k)
    team /= 2 * draws
    single /= 2 * draws
    means = sel.posterior_means()
    gap = float(np.abs(team - single).max())
    c.expect(gap <= tolerance, f"sample_team row frequencies differ from sample(i) by {gap:.3f} > {tolerance}")
    gap = float(np.abs(team - means).max())
    c.expect(gap <= tolerance and not math.isnan(gap),
             f"draw frequencies differ from posterior_means by {gap:.3f} > {tolerance}")
