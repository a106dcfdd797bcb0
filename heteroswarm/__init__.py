"""heteroswarm: heterogeneous robot teams (the ``heteroswarm`` command lives here).

The toolkit's packages are ``abm`` (foraging ABM), ``evolve`` (GA),
``robots_firmware`` (exports and Arduino firmware) and ``analysis``
(tables and figures); this package only holds the command line.
"""
