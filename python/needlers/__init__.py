"""needlers: finite-element robotic needle steering in soft tissue.

Public API (SI units, world frame with ``z`` into the tissue):

- :func:`box_mesh`, :func:`graded_box_mesh`, :class:`Mesh`, :class:`Tissue`: the co-rotational tetrahedral
  tissue model;
- :class:`Needle`, :func:`rcm_orientation`: the co-rotational Timoshenko needle and its RCM base orientation;
- :mod:`needlers.press`: compression checks against closed forms;
- :mod:`needlers.errors`: the exception tree under :class:`NeedlersError`.
"""

from needlers import _core, errors, press
from needlers.errors import NeedlersError
from needlers.needle import Needle, rcm_orientation
from needlers.tissue import Mesh, Tissue, box_mesh, graded_box_mesh

__version__: str = _core.VERSION

__all__ = [
    "Mesh",
    "Needle",
    "NeedlersError",
    "Tissue",
    "__version__",
    "box_mesh",
    "errors",
    "graded_box_mesh",
    "press",
    "rcm_orientation",
]
