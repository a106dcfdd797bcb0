"""heteroswarm: heterogeneous robot teams. This package is the ``heteroswarm``
command line only (one module per subcommand); nothing else imports it.

The toolkit's packages are ``abm`` (the worlds), ``evolve`` (the GA),
``robots_firmware`` (exports and Arduino firmware) and ``analysis``
(experiments and tables).
"""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("heteroswarm")
except _metadata.PackageNotFoundError:  # a checkout on sys.path, not installed
    __version__ = "0+unknown"
