"""Predictors on NGSIM data from Python (docs/python.md): ``evaluate`` runs the library's
evaluation (docs/prediction.md, "Evaluation") on any predictor, the library's or one written in
Python; ``load_dataset`` gives the protocol's tracks, windows and the training tensors."""
import json

from . import _core


def evaluate(predictor, dataset, split="test", horizons_s=(1, 2, 3, 4, 5), shard_index=0, shard_count=1):
    """RMSE at each horizon, ADE and FDE (and the intention metrics of an intention model) of
    `predictor` (a safelane.Predictor, or a name / model file for load_predictor) on a split
    ("train", "validation", "test", "all") of `dataset`, as ``safelane evaluate --json`` gives them."""
    if not isinstance(predictor, _core.Predictor):
        predictor = _core.load_predictor(str(predictor))
    return json.loads(_core.evaluate_text(predictor, dataset, split, list(horizons_s), int(shard_index),
                                          int(shard_count)))
