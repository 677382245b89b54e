"""The training loop and its evaluation: one generation (:mod:`~cceea.loop.coevolution`), team formation and
fitness aggregation (``teams``, ``operators``), the evaluation map (``evaluation``) and the processes that
carry it (``workers``, ``ray_pool``), the random streams (``streams``), the progress metrics (``metrics``),
the shaped rewards of one team (``team_fitness``) and the guard of Ctrl-C (``interrupts``)."""
