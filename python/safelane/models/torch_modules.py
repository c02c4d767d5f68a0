"""PyTorch twins of the toolkit's trajectory predictors (docs/pytorch.md), and their conversion
from and to model files.

``LstmPredictor`` is ``EncoderDecoder`` of include/safelane/prediction/networks.hpp as
``NetworkPredictor::Run`` (src/prediction/predictors.cpp) uses it, ``NioPredictor`` is
``NioNetwork``, ``IntentionPredictor`` is ``IntentionClassifier`` feeding the encoder-decoder:

- input: the raw features of the 16 history steps (``HistoryFeatures``: oldest first, the
  present last; ``safelane evaluate --forecasts`` exports them), standardised in float64 with
  the model's mean and standard deviation, then rounded to float32 (as the C++ does);
- LSTM: encoder ``nn.LSTM(9, He)`` over the history from a zero state, its last hidden state
  fed as the same input at each of the 25 steps of a decoder ``nn.LSTM(He, Hd)``, a linear layer
  ``Hd -> 2`` on every decoder state; NIO: the tapped delay line of the last d steps (the present
  first), ``tanh`` hidden layer, linear output of 50 values (x_1, y_1, x_2, ...);
- output: future positions relative to the present,
  p_k - p_0 = v_0 t_k (cos psi_0, sin psi_0) + s y_k, t_k = k * 0.2 s, s = target_scale_m.

The gate order differs: the model file's LSTM ``W`` is [f; i; a; o] x [h | x] with one bias;
PyTorch's is [i; f; g; o] with separate input and recurrent matrices and two biases.
``from_model_file`` permutes the rows and splits the columns (recurrent bias 0);
``to_model_file`` does the reverse and adds the two biases.

Import needs torch (python3-torch, optional: not installed by scripts/install-deps.sh).
"""
import copy
import os

import torch

from . import model_file as mf

DEFAULT_ARCHITECTURE = {"features": 9, "history_steps": 16, "future_steps": 25, "period_s": 0.2, "nio_delays": 5,
                        "nio_hidden": 32, "encoder_hidden": 48, "decoder_hidden": 48, "classifier_hidden": 32}


def _gate_permutation(hidden):
    """Rows of [f; i; a; o] (the file) as [i; f; g; o] (PyTorch), and back (the swap is its own inverse)."""
    h = hidden
    return torch.cat([torch.arange(h, 2 * h), torch.arange(0, h), torch.arange(2 * h, 4 * h)])


def _blocks_of(name, layer):
    """The model file's weight blocks NAME.W, NAME.b of an nn.LSTM or nn.Linear."""
    with torch.no_grad():
        if isinstance(layer, torch.nn.LSTM):
            p = _gate_permutation(layer.hidden_size)
            W = torch.cat([layer.weight_hh_l0.double(), layer.weight_ih_l0.double()], dim=1)[p]
            b = (layer.bias_ih_l0.double() + layer.bias_hh_l0.double())[p]
        else:
            W, b = layer.weight.double(), layer.bias.double()
        return [mf.make_weight_block(name + ".W", W), mf.make_weight_block(name + ".b", b.unsqueeze(1))]


def _load_blocks(content, name, layer):
    """Sets an nn.LSTM or nn.Linear from the blocks NAME.W, NAME.b of a model file's content."""
    W = torch.tensor(mf.weight_block(content, name + ".W"), dtype=torch.float64)
    b = torch.tensor(mf.weight_block(content, name + ".b"), dtype=torch.float64)[:, 0]
    with torch.no_grad():
        if isinstance(layer, torch.nn.LSTM):
            H = layer.hidden_size
            p = _gate_permutation(H)
            W, b = W[p], b[p]
            layer.weight_hh_l0.copy_(W[:, :H])
            layer.weight_ih_l0.copy_(W[:, H:])
            layer.bias_ih_l0.copy_(b)
            layer.bias_hh_l0.zero_()
        else:
            layer.weight.copy_(W)
            layer.bias.copy_(b)


class _Predictor(torch.nn.Module):
    """What both networks share: the normalisation, the constant-velocity decoding and the
    model file's descriptive fields (name, protocol, training, metrics)."""

    def __init__(self, kind, architecture, normalisation, protocol, name):
        super().__init__()
        self.kind = kind
        self.architecture = dict(architecture)
        self.protocol = copy.deepcopy(protocol)
        self.name = name
        self.training_info, self.metrics = {}, {}
        F = architecture["features"]
        norm = normalisation or {"input_mean": [0.0] * F, "input_std": [1.0] * F, "target_scale_m": 1.0}
        self.register_buffer("input_mean", torch.tensor(norm["input_mean"], dtype=torch.float64))
        self.register_buffer("input_std", torch.tensor(norm["input_std"], dtype=torch.float64))
        self.target_scale_m = float(norm["target_scale_m"])

    def set_normalisation(self, input_mean, input_std, target_scale_m):
        self.input_mean = torch.as_tensor(input_mean, dtype=torch.float64).clone()
        self.input_std = torch.as_tensor(input_std, dtype=torch.float64).clone()
        self.target_scale_m = float(target_scale_m)

    def normalise(self, features):
        """Raw features (B, history, 9) -> the network's float32 input, standardised in float64."""
        x = (torch.as_tensor(features, dtype=torch.float64) - self.input_mean) / self.input_std
        return x.to(self.dtype_of_weights())

    def dtype_of_weights(self):
        return next(self.parameters()).dtype

    def cv_offsets(self, speed_mps, heading_rad):
        """The constant-velocity part v_0 t_k (cos psi_0, sin psi_0), (B, future, 2) float64."""
        N, T = self.architecture["future_steps"], self.architecture["period_s"]
        t = torch.arange(1, N + 1, dtype=torch.float64) * T
        v = torch.as_tensor(speed_mps, dtype=torch.float64)
        psi = torch.as_tensor(heading_rad, dtype=torch.float64)
        # ConstantVelocityOffset: speed * cos(heading) * t, in this order.
        dx = (v * torch.cos(psi))[:, None] * t[None, :]
        dy = (v * torch.sin(psi))[:, None] * t[None, :]
        return torch.stack([dx, dy], dim=-1)

    def targets(self, truth_m, speed_mps, heading_rad):
        """The training target of true future offsets (B, future, 2): (truth - CV) / s, float32."""
        r = torch.as_tensor(truth_m, dtype=torch.float64) - self.cv_offsets(speed_mps, heading_rad)
        return (r / self.target_scale_m).to(self.dtype_of_weights())

    def weight_blocks(self):
        """The weight blocks of every layer (layers(): name in the file, layer), in file order."""
        return [b for name, layer in self.layers() for b in _blocks_of(name, layer)]

    def load_weight_blocks(self, content):
        for name, layer in self.layers():
            _load_blocks(content, name, layer)

    def forward(self, features, speed_mps, heading_rad):
        """Future positions relative to the present (B, future, 2), float64, as NetworkPredictor::Run."""
        y = self.network(self.normalise(features)).to(torch.float64)
        return self.cv_offsets(speed_mps, heading_rad) + self.target_scale_m * y

    def content(self, name=None, training=None, metrics=None):
        """The model file's ``content`` of this module (float32 weights rounded as the C++ writer does)."""
        mean = [float(v) for v in self.input_mean.tolist()]
        std = [float(v) for v in self.input_std.tolist()]
        arch = dict(self.architecture, feature_names=list(mf.FEATURE_NAMES))
        return {"name": name or self.name, "kind": self.kind, "architecture": arch, "protocol": copy.deepcopy(self.protocol),
                "normalisation": {"input_mean": mean, "input_std": std, "target_scale_m": self.target_scale_m},
                "training": training if training is not None else self.training_info,
                "metrics": metrics if metrics is not None else self.metrics,
                "parameters": self.weight_blocks()}


class LstmPredictor(_Predictor):
    """The "lstm" model kind: encoder-decoder LSTM (see the module's docstring)."""

    def __init__(self, architecture=None, normalisation=None, protocol=None, name="torch-lstm"):
        a = dict(DEFAULT_ARCHITECTURE, **(architecture or {}))
        super().__init__("lstm", a, normalisation, protocol, name)
        self.encoder = torch.nn.LSTM(a["features"], a["encoder_hidden"], batch_first=True)
        self.decoder = torch.nn.LSTM(a["encoder_hidden"], a["decoder_hidden"], batch_first=True)
        self.output = torch.nn.Linear(a["decoder_hidden"], 2)

    def network(self, x):
        """Normalised input (B, history, 9) -> normalised residuals (B, future, 2)."""
        _, (h, _) = self.encoder(x)
        ctx = h[-1].unsqueeze(1).expand(-1, self.architecture["future_steps"], -1)
        d, _ = self.decoder(ctx)
        return self.output(d)

    def layers(self):
        """(name in the file, layer) in file order."""
        return [("encoder", self.encoder), ("decoder", self.decoder), ("output", self.output)]


class NioPredictor(_Predictor):
    """The "nio" model kind: time-delay feed-forward network (see the module's docstring)."""

    def __init__(self, architecture=None, normalisation=None, protocol=None, name="torch-nio"):
        a = dict(DEFAULT_ARCHITECTURE, **(architecture or {}))
        super().__init__("nio", a, normalisation, protocol, name)
        self.hidden = torch.nn.Linear(a["features"] * a["nio_delays"], a["nio_hidden"])
        self.output = torch.nn.Linear(a["nio_hidden"], 2 * a["future_steps"])

    def network(self, x):
        steps, d = x.shape[1], self.architecture["nio_delays"]
        tdl = torch.cat([x[:, steps - 1 - k, :] for k in range(d)], dim=1)  # the present first (TappedDelayLine)
        y = self.output(torch.tanh(self.hidden(tdl)))
        return y.reshape(x.shape[0], self.architecture["future_steps"], 2)

    def layers(self):
        return [("nio.hidden", self.hidden), ("nio.output", self.output)]


class IntentionPredictor(LstmPredictor):
    """The "intention" model kind: an LSTM classifier (softmax over keep, left, right) on the same
    history, and the encoder-decoder whose decoder input is the encoder's last state followed by
    the three probabilities (IntentionClassifier and EncoderDecoder with a condition)."""

    def __init__(self, architecture=None, normalisation=None, protocol=None, name="torch-intention"):
        super().__init__(architecture, normalisation, protocol, name)
        a = self.architecture
        self.kind = "intention"
        self.classifier_lstm = torch.nn.LSTM(a["features"], a["classifier_hidden"], batch_first=True)
        self.classifier_output = torch.nn.Linear(a["classifier_hidden"], mf.INTENTION_CLASSES)
        self.decoder = torch.nn.LSTM(a["encoder_hidden"] + mf.INTENTION_CLASSES, a["decoder_hidden"], batch_first=True)

    def intentions(self, x):
        """Normalised input (B, history, 9) -> (B, 3) probabilities of keep, left, right."""
        _, (h, _) = self.classifier_lstm(x)
        return torch.softmax(self.classifier_output(h[-1]), dim=1)

    def network(self, x):
        _, (h, _) = self.encoder(x)
        ctx = torch.cat([h[-1], self.intentions(x)], dim=1).unsqueeze(1).expand(-1, self.architecture["future_steps"], -1)
        d, _ = self.decoder(ctx)
        return self.output(d)

    def layers(self):
        return [("classifier.lstm", self.classifier_lstm), ("classifier.output", self.classifier_output)] + super().layers()


_KINDS = {"lstm": LstmPredictor, "nio": NioPredictor, "intention": IntentionPredictor}


def from_content(content, path="<content>"):
    """A torch module holding the weights of a model file's ``content`` (every kind)."""
    if content.get("kind") not in _KINDS:
        raise mf.ModelFileError(path, f"kind '{content.get('kind')}' has no PyTorch twin here (lstm, nio, intention)")
    arch = {k: content["architecture"][k] for k in DEFAULT_ARCHITECTURE}
    module = _KINDS[content["kind"]](arch, content["normalisation"], content["protocol"], content["name"])
    module.training_info, module.metrics = content.get("training", {}), content.get("metrics", {})
    module.load_weight_blocks(content)
    return module


def from_model_file(path):
    """Reads (and checks) the model file at ``path`` into an LstmPredictor, NioPredictor or IntentionPredictor."""
    return from_content(mf.read_model_file(path), os.fspath(path))


def to_model_file(module, path, name=None, training=None, metrics=None):
    """Writes ``module`` (an LstmPredictor or NioPredictor with its normalisation and a protocol)
    as a model file the C++ side reads (``--variant NAME=FILE``, ``evaluate --model FILE``)."""
    if module.protocol is None:
        raise mf.ModelFileError(os.fspath(path), "missing field 'content.protocol' (give the module the data protocol "
                                                 "it was trained with, e.g. protocol_of('lstm-ngsim'))")
    mf.write_model_file(path, module.content(name, training, metrics))


def protocol_of(model_path):
    """The data protocol stored in a model file (for a module trained on the same windows)."""
    return mf.read_model_file(model_path)["protocol"]
