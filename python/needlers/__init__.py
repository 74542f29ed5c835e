"""needlers: finite-element robotic needle steering in soft tissue."""

from needlers._core import VERSION as __version__

__all__ = ["__version__"]
