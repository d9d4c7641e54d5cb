"""The project's error types: bad input (exit status 2 on the command line)."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: a parameter, an option or a file. The message is one line that names it."""


class ParameterError(InputError):
    """A parameter is missing, unknown or outside its allowed range."""


class FileFormatError(InputError):
    """A file is missing, not HDF5, truncated, incomplete or of an incompatible format."""
