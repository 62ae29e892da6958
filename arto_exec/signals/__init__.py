"""Preprocessing of 500 Hz force/torque recordings, one tested function per step (the paper's pipeline).

``frames``: base -> TCP rotation of the wrench; ``filters``: Butterworth low-pass; ``transient``: energy-based
transient isolation (buttons); ``length``: padding / trimming to a type's target length; ``pose``: delta-pose
channels; ``scaling``: standard scaling fitted on training data; ``cwt``: Morlet scaleograms; ``augment``: the safe
augmentations (time dilation, translation, white noise); ``pipeline``: the per-type chain; ``analysis``: channel
selection and branch grouping from training data.
"""

from .pipeline import CHANNELS, PreprocessConfig, Preprocessed, preprocess

__all__ = ["CHANNELS", "PreprocessConfig", "Preprocessed", "preprocess"]
