"""Running experiments: the configuration (``config``, with the readers of older formats in ``compat`` and
the error type in ``errors``), the Python API (``api``: train and load results), the results folder
(``results``, ``provenance``, ``callbacks``) and the memory check before allocating (``memory``). Sweeps of
many runs are :mod:`cceea.sweep`."""
