"""The default validator plugin: the shipped (or given) trained model of a component type, or abstention."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..plugins import hookimpl
from .model_io import METADATA, ModelError, load_model
from .validator import AbstainingValidator, ModelValidator

MODELS_ENV = "ARTO_MODELS"


def models_root() -> Path:
    """``$ARTO_MODELS`` if set, else ``models/`` of the source tree this package sits in."""
    env = os.environ.get(MODELS_ENV)
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "models"


def validator_for(type_name: str, model_dir: Path | str | None = None) -> ModelValidator | AbstainingValidator:
    """``model_dir`` is the type's model folder; None => ``<models root>/<type>/``. Never raises for a missing or
    refused model: the validator abstains with the reason instead."""
    d = Path(model_dir) if model_dir is not None else models_root() / type_name
    # a run's --models folder may hold one sub-folder per type
    if not (d / METADATA).is_file() and (d / type_name / METADATA).is_file():
        d = d / type_name
    if not (d / METADATA).is_file():
        return AbstainingValidator(type_name, f"no trained model for {type_name} (looked in {d})", d)
    try:
        model = load_model(d)
    except ModelError as exc:
        return AbstainingValidator(type_name, str(exc), d)
    if model.type_name != type_name:
        return AbstainingValidator(type_name, f"model in {d} is for {model.type_name!r}, not {type_name!r}", d)
    return ModelValidator(model, d)


@hookimpl
def arto_validator(component_type: Any, model_dir: Any) -> Any:
    return validator_for(component_type.name, model_dir)
