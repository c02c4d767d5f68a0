"""PyTorch twins of the toolkit's trajectory predictors (docs/pytorch.md), and their conversion
from and to model files.

``LstmPredictor`` is ``EncoderDecoder`` of include/safelane/prediction/networks.hpp as
``NetworkPredictor::Run`` (src/prediction/predictors.cpp) uses it, and ``NioPredictor`` is
``NioNetwork``:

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

    def weight_blocks(self):
        blocks = []
        for prefix, lstm in (("encoder", self.encoder), ("decoder", self.decoder)):
            H = lstm.hidden_size
            p = _gate_permutation(H)
            with torch.no_grad():
                W = torch.cat([lstm.weight_hh_l0.double(), lstm.weight_ih_l0.double()], dim=1)[p]
                b = (lstm.bias_ih_l0.double() + lstm.bias_hh_l0.double())[p]
            blocks += [mf.make_weight_block(prefix + ".W", W), mf.make_weight_block(prefix + ".b", b.unsqueeze(1))]
        with torch.no_grad():
            blocks += [mf.make_weight_block("output.W", self.output.weight.double()),
                       mf.make_weight_block("output.b", self.output.bias.double().unsqueeze(1))]
        return blocks

    def load_weight_blocks(self, content):
        with torch.no_grad():
            for prefix, lstm in (("encoder", self.encoder), ("decoder", self.decoder)):
                H = lstm.hidden_size
                p = _gate_permutation(H)
                W = torch.tensor(mf.weight_block(content, prefix + ".W"), dtype=torch.float64)[p]
                b = torch.tensor(mf.weight_block(content, prefix + ".b"), dtype=torch.float64)[p, 0]
                lstm.weight_hh_l0.copy_(W[:, :H])
                lstm.weight_ih_l0.copy_(W[:, H:])
                lstm.bias_ih_l0.copy_(b)
                lstm.bias_hh_l0.zero_()
            self.output.weight.copy_(torch.tensor(mf.weight_block(content, "output.W"), dtype=torch.float64))
            self.output.bias.copy_(torch.tensor(mf.weight_block(content, "output.b"), dtype=torch.float64)[:, 0])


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

    def weight_blocks(self):
        with torch.no_grad():
            return [mf.make_weight_block("nio.hidden.W", self.hidden.weight.double()),
                    mf.make_weight_block("nio.hidden.b", self.hidden.bias.double().unsqueeze(1)),
                    mf.make_weight_block("nio.output.W", self.output.weight.double()),
                    mf.make_weight_block("nio.output.b", self.output.bias.double().unsqueeze(1))]

    def load_weight_blocks(self, content):
        with torch.no_grad():
            for layer, name in ((self.hidden, "nio.hidden"), (self.output, "nio.output")):
                layer.weight.copy_(torch.tensor(mf.weight_block(content, name + ".W"), dtype=torch.float64))
                layer.bias.copy_(torch.tensor(mf.weight_block(content, name + ".b"), dtype=torch.float64)[:, 0])


_KINDS = {"lstm": LstmPredictor, "nio": NioPredictor}


def from_content(content, path="<content>"):
    """A torch module holding the weights of a model file's ``content`` (kinds lstm and nio)."""
    if content.get("kind") not in _KINDS:
        raise mf.ModelFileError(path, f"kind '{content.get('kind')}' has no PyTorch twin here (lstm, nio)")
    arch = {k: content["architecture"][k] for k in DEFAULT_ARCHITECTURE}
    module = _KINDS[content["kind"]](arch, content["normalisation"], content["protocol"], content["name"])
    module.training_info, module.metrics = content.get("training", {}), content.get("metrics", {})
    module.load_weight_blocks(content)
    return module


def from_model_file(path):
    """Reads (and checks) the model file at ``path`` into an LstmPredictor or NioPredictor."""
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
