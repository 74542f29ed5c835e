"""The pretrained ELM shipped with the package: ``default`` (``default.npz`` + ``default.json``).

It is the default recipe (:data:`needlers.pipeline.DEFAULT_RECIPE`: ``needlers train --preset steer`` with one
DAgger round of 30 straight rollouts and 30 exploration curves) trained on the default
scene's straight dataset (``needlers generate``); its JSON records that scene's content hash and the dataset's
manifest checksum, so using it on another scene is refused unless the user allows the mismatch. ``needlers
reproduce`` trains the same recipe from scratch.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from needlers.errors import InvalidParameterError

__all__ = ["PRETRAINED_NAME", "pretrained_model_path"]

PRETRAINED_NAME = "default"


def pretrained_model_path() -> Path:
    """Path (without suffix) of the shipped model; a missing file is an error naming it."""
    base = Path(str(resources.files(__package__))) / PRETRAINED_NAME
    for suffix in (".npz", ".json"):
        if not base.with_suffix(suffix).is_file():
            raise InvalidParameterError(
                f"the package's pretrained model {str(base.with_suffix(suffix))!r} is missing; "
                "reinstall needlers or pass a model of your own (CLI: --model)"
            )
    return base
