"""What a rover senses: the sensor registry, the paper's density sensor and three that show what POIs need.

A sensor fills one row per rover per step from the positions, the types and the POIs; the policy's input
width follows it. Each :class:`Sensor` declares its width as a function of the number of types K and
carries its kernel, a jitted function with the fixed signature :data:`SENSOR_SIGNATURE`::

    fill(pos (N, 2) f8, types (N,) i8, poi_xy (P, 2) f8, poi_value (P,) f8, poi_radius (P,) f8,
         poi_need (P, K) i8, out (N, W) f8, scratch (N, W) f8) -> None

It must write every entry of ``out`` (``scratch`` is its own, same shape, content undefined on entry) and
read nothing else. The rollout receives the kernel as a first-class function of that signature (a numba
``cfunc``), so one compiled rollout serves every sensor and stays in numba's on-disk cache; a sensor
defined anywhere (a test file, a notebook) plugs in through :func:`register_sensor` without touching
this package. ``domain.sensor`` names one; ``density`` is the default; ``needs``, ``own_needs`` and
``open_needs`` add requirement channels to it (docs/design.md#sensor).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import cfunc, njit, types

from domains.rover.rewards import InputError, as_float_array, as_int_array, observation_reach, reach_distance

__all__ = ["SENSOR_SIGNATURE", "Sensor", "SENSORS", "register_sensor", "get_sensor", "sensor_names",
           "density_into", "needs_into", "own_needs_into", "open_needs_into", "quadrant", "sense"]

#: The signature every sensor kernel has (see the module docstring).
SENSOR_SIGNATURE = types.void(types.float64[:, ::1], types.int64[::1], types.float64[:, ::1], types.float64[::1],
                              types.float64[::1], types.int64[:, ::1], types.float64[:, ::1], types.float64[:, ::1])


@dataclass(frozen=True)
class Sensor:
    """One sensor of the registry: its ``domain.sensor`` name, width, kernel and meaning.

    ``width(K)`` is the row length for K types; ``kernel`` the numba ``cfunc`` the rollout calls;
    ``fill`` the plain jitted (or Python) function it was built from, which tests compare it with.
    """

    name: str
    width: Callable[[int], int]
    kernel: object
    fill: Callable
    doc: str

    def row_width(self, n_types: int) -> int:
        """Its row length for ``n_types`` types, checked: InputError unless ``width`` gives a positive integer."""
        width = self.width(int(n_types))
        if isinstance(width, bool) or not isinstance(width, int | np.integer) or width < 1:
            raise InputError(f"sensor {self.name!r}: its width for {n_types} types must be a positive integer, "
                             f"got {width!r}")
        return int(width)


#: The registered sensors, by name (``domain.sensor``).
SENSORS: dict[str, Sensor] = {}


def register_sensor(name: str, width: Callable[[int], int], fill: Callable, doc: str = "") -> Sensor:
    """Register a sensor: ``fill`` is a jitted or plain function of :data:`SENSOR_SIGNATURE`'s arguments.

    Returns the :class:`Sensor`. A name already registered is replaced (re-running a notebook cell).
    The kernel is compiled here, once; ``width`` must give a positive integer for every K >= 1.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"sensor name: expected an identifier, got {name!r}")
    py = getattr(fill, "py_func", fill)
    sensor = Sensor(name, width, cfunc(SENSOR_SIGNATURE, cache=True)(py), fill, doc)
    SENSORS[name] = sensor
    return sensor


def sensor_names() -> tuple[str, ...]:
    """The registered sensor names, in registration order."""
    return tuple(SENSORS)


def get_sensor(name: str) -> Sensor:
    """The sensor called ``name``; InputError naming the registered ones otherwise."""
    try:
        return SENSORS[name]
    except (KeyError, TypeError):
        raise InputError(f"sensor: {name!r} is not one of {', '.join(SENSORS)}") from None


# --------------------------------------------------------------------------------------------------------
# the density sensor (the paper's)
# --------------------------------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def quadrant(dx: float, dy: float) -> int:
    """Quadrant 0..3 of the angle of (dx, dy) in [0, 360): [0,90) [90,180) [180,270) [270,360).

    Decided from the signs instead of atan2 (same answer, including the axes: +x is 0, +y is 1, -x is 2,
    -y is 3, and the zero vector, whose atan2 is 0, is 0).
    """
    if dx > 0.0 and dy >= 0.0:
        return 0
    if dx <= 0.0 and dy > 0.0:
        return 1
    if dx < 0.0 and dy <= 0.0:
        return 2
    if dy < 0.0:
        return 3
    return 0


@njit(cache=True, inline="always")
def poi_distance_quadrant(poi_xy, i, ax, ay):
    """``(d, q)`` of POI ``i`` seen from ``(ax, ay)``: ``d = max(distance, 1)`` and its :func:`quadrant`."""
    dx = poi_xy[i, 0] - ax
    dy = poi_xy[i, 1] - ay
    d = math.sqrt(dx * dx + dy * dy)
    if d < 1.0:
        d = 1.0
    return d, quadrant(dx, dy)


@njit(cache=True)
def density_into(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, counts):
    """The density sensor, ``4 + 4K`` wide: column q the mean of ``V_i / d`` over the POIs in quadrant q,
    column ``4 + 4k + q`` the mean of ``1 / d`` over the other rovers of type k there (empty: 0)."""
    n_rovers = pos.shape[0]
    n_pois = poi_xy.shape[0]
    n_cols = 4 + 4 * poi_need.shape[1]
    for a in range(n_rovers):
        for c in range(n_cols):
            out[a, c] = 0.0
            counts[a, c] = 0.0
    for a in range(n_rovers):
        ax = pos[a, 0]
        ay = pos[a, 1]
        for i in range(n_pois):
            d, q = poi_distance_quadrant(poi_xy, i, ax, ay)
            out[a, q] += poi_value[i] / d
            counts[a, q] += 1.0
        # Each pair once: b - a and a - b are exact negatives, so both rovers see the same distance and
        # opposite quadrants, and every row still sums its terms in increasing rover order.
        for b in range(a + 1, n_rovers):
            dx = pos[b, 0] - ax
            dy = pos[b, 1] - ay
            d = math.sqrt(dx * dx + dy * dy)
            if d < 1.0:
                d = 1.0
            inv = 1.0 / d
            col = 4 + 4 * types[b] + quadrant(dx, dy)
            out[a, col] += inv
            counts[a, col] += 1.0
            col = 4 + 4 * types[a] + quadrant(-dx, -dy)
            out[b, col] += inv
            counts[b, col] += 1.0
    for a in range(n_rovers):
        for c in range(n_cols):
            if counts[a, c] > 0.0:
                out[a, c] /= counts[a, c]


def density_width(n_types: int) -> int:
    """The density sensor's width, ``4 + 4K``."""
    return 4 + 4 * int(n_types)


register_sensor("density", density_width, density_into,
                "the paper's: value density of POIs and density of each type's rovers, per quadrant (4 + 4K)")


# --------------------------------------------------------------------------------------------------------
# sensors that show what POIs need (docs/design.md#sensor)
# --------------------------------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _poi_total_need(poi_need, i):
    """POI i's total need m (its row sum: the coupling in every generated world)."""
    m = 0
    for k in range(poi_need.shape[1]):
        m += poi_need[i, k]
    return m


@njit(cache=True, inline="always")
def _clear_channels(out, counts, base, n_cols):
    """Zero the requirement channels ``out[:, base:base + n_cols]`` and their per-quadrant POI counts."""
    for a in range(out.shape[0]):
        for c in range(base, base + n_cols):
            out[a, c] = 0.0
        for q in range(4):
            counts[a, base + q] = 0.0


@njit(cache=True, inline="always")
def _channel_means(out, counts, base, n_cols):
    """Each requirement channel's sum over its quadrant's POIs made a mean (an empty quadrant stays 0)."""
    for a in range(out.shape[0]):
        for c in range(n_cols):
            n = counts[a, base + (c % 4)]
            if n > 0.0:
                out[a, base + c] /= n


@njit(cache=True)
def _need_shares_into(pos, types, poi_xy, poi_value, poi_need, own, out, counts):
    """The requirement channels after the density entries (column ``4 + 4K`` on): per quadrant q, the mean
    over the POIs there of ``V_i * need_ik / (m_i * d)``, for every type k (``own`` False: 4K columns) or for
    the sensing rover's own type only (``own`` True: 4 columns). A POI needing no rover adds 0 (it still
    counts in its quadrant's mean, as in the density entries)."""
    n_rovers = pos.shape[0]
    n_types = poi_need.shape[1]
    base = 4 + 4 * n_types
    n_cols = 4 if own else 4 * n_types
    _clear_channels(out, counts, base, n_cols)
    for a in range(n_rovers):
        ax = pos[a, 0]
        ay = pos[a, 1]
        for i in range(poi_xy.shape[0]):
            d, q = poi_distance_quadrant(poi_xy, i, ax, ay)
            counts[a, base + q] += 1.0
            m = _poi_total_need(poi_need, i)
            if m == 0:
                continue
            scale = poi_value[i] / (m * d)
            if own:
                out[a, base + q] += scale * poi_need[i, types[a]]
            else:
                for k in range(n_types):
                    out[a, base + 4 * k + q] += scale * poi_need[i, k]
    _channel_means(out, counts, base, n_cols)


@njit(cache=True)
def needs_into(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, scratch):
    """The ``needs`` sensor, ``4 + 8K`` wide: the density entries, then column ``4 + 4K + 4k + q`` the mean
    over the POIs in quadrant q of ``V_i * need_ik / (m_i * d)``, the share of a POI's value type k holds."""
    density_into(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, scratch)
    _need_shares_into(pos, types, poi_xy, poi_value, poi_need, False, out, scratch)


@njit(cache=True)
def own_needs_into(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, scratch):
    """The ``own_needs`` sensor, ``4 + 4K + 4`` wide: the density entries, then column ``4 + 4K + q`` the mean
    over the POIs in quadrant q of ``V_i * need_i,type(j) / (m_i * d)``, the share the sensing rover's own
    type holds."""
    density_into(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, scratch)
    _need_shares_into(pos, types, poi_xy, poi_value, poi_need, True, out, scratch)


@njit(cache=True)
def _open_shares_into(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, counts):
    """The open-need channels after the density entries: column ``4 + 4K + 4k + q`` the mean over the POIs
    in quadrant q of ``V_i * open_ik / (m_i * d)``, ``open_ik = max(need_ik - n_ik, 0)`` with ``n_ik`` the
    rovers of type k observing POI i now (the reward kernels' rule, the sensing rover included)."""
    n_rovers = pos.shape[0]
    n_types = poi_need.shape[1]
    base = 4 + 4 * n_types
    _clear_channels(out, counts, base, 4 * n_types)
    for i in range(poi_xy.shape[0]):
        px = poi_xy[i, 0]
        py = poi_xy[i, 1]
        reach = observation_reach(poi_radius[i])
        m = _poi_total_need(poi_need, i)
        for a in range(n_rovers):
            q = poi_distance_quadrant(poi_xy, i, pos[a, 0], pos[a, 1])[1]
            counts[a, base + q] += 1.0
        for k in range(n_types):
            missing = poi_need[i, k]
            for r in range(n_rovers):
                if missing > 0 and types[r] == k and reach_distance(pos[r, 0] - px, pos[r, 1] - py,
                                                                    reach) <= poi_radius[i]:
                    missing -= 1
            if missing <= 0:
                continue
            for a in range(n_rovers):
                d, q = poi_distance_quadrant(poi_xy, i, pos[a, 0], pos[a, 1])
                out[a, base + 4 * k + q] += poi_value[i] / (m * d) * missing
    _channel_means(out, counts, base, 4 * n_types)


@njit(cache=True)
def open_needs_into(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, scratch):
    """The ``open_needs`` sensor, ``4 + 8K`` wide: the density entries, then column ``4 + 4K + 4k + q`` the
    mean over the POIs in quadrant q of ``V_i * open_ik / (m_i * d)``, the share of a POI's value that type
    k holds and that no rover of type k observing it now fills."""
    density_into(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, scratch)
    _open_shares_into(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, scratch)


register_sensor("needs", lambda k: 4 + 8 * int(k), needs_into,
                "the density entries, then per type and quadrant the share of the POIs' value that type holds "
                "(4 + 8K)")
register_sensor("own_needs", lambda k: 8 + 4 * int(k), own_needs_into,
                "the density entries, then per quadrant the share of the POIs' value the rover's own type holds "
                "(4 + 4K + 4)")
register_sensor("open_needs", lambda k: 4 + 8 * int(k), open_needs_into,
                "the density entries, then per type and quadrant the share of the POIs' value that type holds and "
                "no observing rover of that type fills now (4 + 8K)")


# --------------------------------------------------------------------------------------------------------
# the checked wrapper (the kernel contract's sense)
# --------------------------------------------------------------------------------------------------------


@njit(cache=True)
def _sense_core(kernel, pos, types, poi_xy, poi_value, poi_radius, poi_need, width):
    out = np.empty((pos.shape[0], width))
    scratch = np.empty((pos.shape[0], width))
    kernel(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, scratch)
    return out


def sense(pos, types, poi_xy, poi_value, n_types: int, *, sensor: str = "density", poi_radius=None,
          poi_need=None) -> np.ndarray:
    """Every rover's sensor row in one state (the kernel contract's ``sense``).

    Parameters
    ----------
    pos
        (N, 2) float array of rover positions.
    types
        (N,) int array of rover types in 0..n_types-1.
    poi_xy, poi_value
        (P, 2) and (P,) POI positions and values.
    n_types
        number of rover types K.
    sensor
        a registered sensor name (:data:`SENSORS`); ``density`` by default.
    poi_radius, poi_need
        (P,) and (P, K), for sensors that read them (zeros when not given).

    Returns
    -------
    numpy.ndarray
        (N, W) float array, W the sensor's width: for ``density`` (4 + 4K), column q (0..3) is the mean of
        ``V_i / d`` over POIs in quadrant q of the sensing rover, column ``4 + 4k + q`` the mean of ``1 / d``
        over the other rovers of type k in quadrant q; ``d = max(distance, 1)``, empty quadrants read 0.
    """
    chosen = get_sensor(sensor)
    pos = as_float_array("pos", pos, 2, 2)
    types = as_int_array("types", types, 1)
    poi_xy = as_float_array("poi_xy", poi_xy, 2, 2)
    poi_value = as_float_array("poi_value", poi_value, 1)
    if isinstance(n_types, bool) or not isinstance(n_types, int | np.integer) or n_types < 1:
        raise InputError(f"n_types: expected a positive integer, got {n_types!r}")
    if types.shape[0] != pos.shape[0]:
        raise InputError(f"types: length {types.shape[0]} differs from the {pos.shape[0]} rovers of pos")
    if poi_value.shape[0] != poi_xy.shape[0]:
        raise InputError(f"poi_value: length {poi_value.shape[0]} differs from the {poi_xy.shape[0]} POIs")
    if types.size and (types.min() < 0 or types.max() >= n_types):
        raise InputError(f"types: rover types must lie in 0..{n_types - 1}")
    n_pois = poi_xy.shape[0]
    radius = np.zeros(n_pois) if poi_radius is None else as_float_array("poi_radius", poi_radius, 1)
    need = np.zeros((n_pois, int(n_types)), np.int64) if poi_need is None else as_int_array("poi_need", poi_need, 2)
    if radius.shape != (n_pois,) or need.shape != (n_pois, int(n_types)):
        raise InputError(f"poi_radius, poi_need: expected shapes ({n_pois},) and ({n_pois}, {int(n_types)})")
    return _sense_core(chosen.kernel, pos, types, poi_xy, poi_value, radius, need, chosen.row_width(n_types))


sense.py_func = density_into.py_func
sense.jitted = _sense_core
