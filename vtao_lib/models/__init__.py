"""The masked Visual-Tactile-Action-Object transformer (paper, Method B)."""

from vtao_lib.models.masking import ModalityMask, random_masking
from vtao_lib.models.vtao import VTAOModel, build_model, model_summary

__all__ = ["ModalityMask", "VTAOModel", "build_model", "model_summary", "random_masking"]
