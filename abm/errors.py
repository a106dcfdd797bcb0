"""Errors the toolkit raises for bad input."""


class ConfigError(ValueError):
    """A config field, parameter or input file is wrong.

    The message is one line that names the field and what is allowed; the CLI
    prints it as it is and exits with status 2.
    """
