"""Where a model comes from: the scene its training data was simulated on, and the check before a rollout.

A scene is identified by :func:`scene_sha256`, the SHA-256 of its resolved configuration parsed and written
back as canonical JSON (sorted keys), so comments, whitespace and key order do not change it but any value
does. A model records ``{"name", "sha256"}`` of its scene (:func:`scene_record`); it learned that scene's
needle-tissue mechanics, so :func:`check_model_scene` refuses to steer another scene with it unless the caller
says ``allow_scene_mismatch=True``.
"""

from __future__ import annotations

import functools
import hashlib
import json
import sys
import warnings
from pathlib import Path
from typing import Any

from needlers.elm import ELMRegressor
from needlers.errors import ConfigError, InvalidParameterError, SceneMismatchError, SceneMismatchWarning
from needlers.scenes import BUILTIN_SCENES, builtin_scene_text, resolve_scene

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "DEFAULT_SCENE_NAME",
    "check_model_scene",
    "dataset_scene_toml",
    "scene_name",
    "scene_record",
    "scene_sha256",
]

DEFAULT_SCENE_NAME = "default"
ALLOW_FLAG = "--allow-scene-mismatch"


def scene_sha256(scene_text: str) -> str:
    """SHA-256 (hex) of a scene TOML document's values as canonical JSON.

    Pass a *resolved* scene (``resolve_scene(scene).scene_toml``): the overrides alone would hash differently
    from the same scene written out in full.
    """
    try:
        document = tomllib.loads(scene_text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"cannot hash the scene: it is not valid TOML ({error})") from None
    text = json.dumps(document, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@functools.lru_cache(maxsize=1)
def _known_scenes() -> dict[str, str]:
    """Hash -> name of the built-in default scene and of every packaged scene."""
    known = {scene_sha256(resolve_scene(None).scene_toml): DEFAULT_SCENE_NAME}
    for name in BUILTIN_SCENES:
        known.setdefault(scene_sha256(resolve_scene(builtin_scene_text(name)).scene_toml), name)
    return known


def scene_name(scene_text: str) -> str | None:
    """``"default"`` or the packaged scene's name when the resolved ``scene_text`` is one of them."""
    return _known_scenes().get(scene_sha256(scene_text))


def scene_record(scene_text: str, name: str | None = None) -> dict[str, str | None]:
    """``{"name", "sha256"}`` of a resolved scene; ``name`` defaults to the known scene it equals, if any."""
    return {"name": name if name is not None else scene_name(scene_text), "sha256": scene_sha256(scene_text)}


def dataset_scene_toml(manifest: dict[str, Any]) -> str | None:
    """A dataset's scene, resolved again by this package, from its manifest; ``None`` if it has none.

    Resolving again makes a dataset and a rollout on the same scene hash alike even if the package has since
    gained a key with a default value; a stored scene this package can no longer read is returned as stored.
    """
    configuration = manifest.get("configuration")
    text = configuration.get("scene_toml") if isinstance(configuration, dict) else None
    if not isinstance(text, str):
        return None
    try:
        return resolve_scene(text).scene_toml
    except ConfigError:
        return text


def _describe(name: Any, sha256: str) -> str:
    return f"{name!r} (sha256 {sha256[:12]})" if name else f"sha256 {sha256[:12]}"


def check_model_scene(
    model: ELMRegressor,
    scene_text: str,
    *,
    scene_label: str | None = None,
    allow_scene_mismatch: bool = False,
    model_path: str | Path | None = None,
) -> None:
    """Refuse to roll ``model`` out on the resolved scene ``scene_text`` unless it was trained on it.

    ``scene_label`` names the run's scene in messages (a file or packaged name; default: the known scene it
    equals). A model without a recorded scene (saved by an older version) is accepted with a
    :class:`~needlers.errors.SceneMismatchWarning`; so is a mismatch when ``allow_scene_mismatch`` is true.
    Otherwise a mismatch raises :class:`~needlers.errors.SceneMismatchError` naming the model, both scenes and
    the CLI flag that allows it.
    """
    if not isinstance(allow_scene_mismatch, bool):
        raise InvalidParameterError(
            f"`allow_scene_mismatch` must be True or False, got {allow_scene_mismatch!r}"
        )
    name = f"model {str(model_path)!r}" if model_path is not None else "the model"
    recorded = model.metadata.get("scene")
    if not isinstance(recorded, dict) or not isinstance(recorded.get("sha256"), str):
        warnings.warn(
            f"{name} does not record the scene it was trained on (saved by an older version); "
            "whether it suits this scene cannot be checked",
            SceneMismatchWarning,
            stacklevel=2,
        )
        return
    trained_on: str = recorded["sha256"]
    current = scene_sha256(scene_text)
    if trained_on == current:
        return
    label = scene_label if scene_label is not None else scene_name(scene_text)
    detail = (
        f"{name} was trained on scene {_describe(recorded.get('name'), trained_on)}, "
        f"not on this run's scene {_describe(label, current)}"
    )
    if not allow_scene_mismatch:
        raise SceneMismatchError(
            f"{detail}; train a model on this scene, or pass {ALLOW_FLAG} "
            "(allow_scene_mismatch=True) to use it anyway"
        )
    warnings.warn(f"{detail}; used anyway ({ALLOW_FLAG})", SceneMismatchWarning, stacklevel=2)
