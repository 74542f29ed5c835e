"""needlers: finite-element robotic needle steering in soft tissue.

Public API (SI units, world frame with ``z`` into the tissue):

- :func:`box_mesh`, :class:`Mesh`, :class:`Tissue`: the co-rotational tetrahedral tissue model;
- :mod:`needlers.press`: compression checks against closed forms;
- :mod:`needlers.errors`: the exception tree under :class:`NeedlersError`.
"""

from needlers import errors, press
from needlers._core import VERSION as __version__
from needlers.errors import NeedlersError
from needlers.tissue import Mesh, Tissue, box_mesh

__all__ = ["Mesh", "NeedlersError", "Tissue", "__version__", "box_mesh", "errors", "press"]
