"""The exception tree of needlers.

Every error raised by the package derives from :class:`NeedlersError`. Errors about user input also derive
from :class:`ValueError`, numerical failures from :class:`RuntimeError`, so generic handlers keep working.

- ``NeedlersError``
    - ``InvalidParameterError`` (``ValueError``): a parameter has the wrong shape, dtype or value.
    - ``InvalidMeshError`` (``ValueError``): a mesh index is out of range or an element is degenerate or
      inverted.
    - ``ConfigError`` (``ValueError``): a scene configuration has an unknown, missing or out-of-range key.
    - ``DatasetError`` (``ValueError``): a dataset folder is missing, corrupt, or from another configuration.
    - ``SceneMismatchError`` (``ValueError``): a model is used on a scene other than the one it was trained
      on.
    - ``SolverError`` (``RuntimeError``): a factorisation or linear solve failed (e.g. a singular system).
    - ``DivergenceError`` (``RuntimeError``): a simulation produced non-finite values (inverted foam
      elements are counted in ``StepReport.tissue_inverted_elements``, not an error).
    - ``BackendError`` (``RuntimeError``): a batch's distributed backend cannot be used (Ray is not
      installed, the cluster cannot be joined, a node runs another needlers version).

Warnings derive from :class:`NeedlersWarning` (``UserWarning``); the CLI prints them as ``warning: ...``.
"""

from __future__ import annotations


class NeedlersError(Exception):
    """Base class of every needlers error."""


class InvalidParameterError(NeedlersError, ValueError):
    """A parameter has the wrong shape, dtype or value; the message names it and what was expected."""


class InvalidMeshError(NeedlersError, ValueError):
    """A mesh is malformed; the message names the element or index."""


class ConfigError(NeedlersError, ValueError):
    """A scene configuration is invalid; the message names the key."""


class DatasetError(NeedlersError, ValueError):
    """A dataset folder is missing, corrupt, or was made with a different configuration."""


class SceneMismatchError(NeedlersError, ValueError):
    """A model was trained on another scene than the one it is asked to steer; the message names both."""


class SolverError(NeedlersError, RuntimeError):
    """A linear system could not be factorised or solved."""


class DivergenceError(NeedlersError, RuntimeError):
    """A simulation diverged; the message says where."""


class BackendError(NeedlersError, RuntimeError):
    """The backend a batch was asked to run on cannot be used; the message says why and what to do."""


class NeedlersWarning(UserWarning):
    """Base class of every needlers warning."""


class SceneMismatchWarning(NeedlersWarning):
    """A model is used on a scene other than its own (allowed by the caller), or its scene is unknown."""


__all__ = [
    "BackendError",
    "ConfigError",
    "DatasetError",
    "DivergenceError",
    "InvalidMeshError",
    "InvalidParameterError",
    "NeedlersError",
    "NeedlersWarning",
    "SceneMismatchError",
    "SceneMismatchWarning",
    "SolverError",
]
