"""Prediction model files from Python (docs/prediction.md, "Model files"; docs/pytorch.md).

- ``model_file``: ``read_model_file``, ``write_model_file``, ``checksum`` and the weight layout
  of each model kind (standard library only);
- ``windows``: ``read_window_forecasts``, the windows, features and forecasts that
  ``safelane evaluate --forecasts`` exports (numpy);
- ``torch_modules``: ``LstmPredictor``, ``NioPredictor`` and ``IntentionPredictor``, PyTorch twins of the C++ networks,
  with ``from_model_file`` and ``to_model_file`` (needs the optional python3-torch).
"""
from .model_file import ModelFileError, checksum, read_model_file, write_model_file  # noqa: F401
