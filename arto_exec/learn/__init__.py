"""Validators: networks (``nets``), training (``train``), calibration and abstention (``calibration``, ``ood``,
``policy``), Grad-CAM (``gradcam``) and its plausibility check, evaluation (``metrics``), model files
(``model_io``), the validator objects (``validator``), the plugin (``plugin``) and the CLI (``cli``)."""
