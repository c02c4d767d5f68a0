"""Reading and writing safelane prediction model files (docs/prediction.md, "Model files").

A model file is JSON ``{"checksum_fnv1a64": ..., "content": {...}, "format":
"safelane-prediction-model", "format_version": 1}``. The checksum is FNV-1a 64 (offset basis
1469598103934665603) over the bytes of ``content`` exactly as they stand in the file, so a
writer serialises ``content`` once, hashes those bytes and embeds them unchanged.

``read_model_file`` makes the checks the C++ loader (``src/prediction/model.cpp``, ``LoadModel``)
makes, in the same order, and raises :class:`ModelFileError` naming the file and the field;
``write_model_file`` validates ``content`` the same way before writing.
"""
import json
import math
import os

FORMAT = "safelane-prediction-model"
FORMAT_VERSION = 1
FNV_OFFSET = 1469598103934665603  # the project's offset basis (one digit short of FNV's; kept)
FNV_PRIME = 1099511628211
KINDS = ("nio", "lstm", "intention", "social")
# The social model's neighbour slots (include/safelane/prediction/neighbour_grid.hpp).
NEIGHBOUR_SLOT_NAMES = ("leader", "follower", "left_leader", "left_follower", "right_leader", "right_follower",
                        "left_second_leader", "right_second_leader")
NEIGHBOUR_SLOTS = len(NEIGHBOUR_SLOT_NAMES)
NEIGHBOUR_FEATURE_NAMES = ("present", "rel_x_m", "rel_y_m", "rel_speed_mps", "lateral_speed_mps", "lane_offset_m",
                           "accel_mps2")
NEIGHBOUR_FEATURES = len(NEIGHBOUR_FEATURE_NAMES)
NEIGHBOUR_POOLINGS = ("concat", "mean")  # the slots' encodings side by side, or their masked mean
# The learned lane-change planner's kind (include/safelane/planning/lstm_lane_change_planner.hpp):
# the same envelope, its own content (LoadLstmLaneChangePlanner).
PLANNER_KIND = "lc-planner"
PLANNER_FEATURES = 14  # kLaneChangeFeatureCount (include/safelane/planning/lane_change_example.hpp)
# FeatureNames() in include/safelane/prediction/dataset.hpp, in this order.
FEATURE_NAMES = ("dx_m", "dy_m", "speed_mps", "accel_mps2", "lane_offset_m", "leader_present", "leader_gap_m",
                 "time_headway_s", "leader_rel_speed_mps")
INTENTION_CLASSES = 3  # keep, left, right
ARCHITECTURE_INTS = ("features", "history_steps", "future_steps", "nio_delays", "nio_hidden", "encoder_hidden",
                     "decoder_hidden", "classifier_hidden")
# ArchitectureOptions::Validate's upper bounds (a corrupt file must not allocate gigabytes).
ARCHITECTURE_MAX = {"history_steps": 1000, "future_steps": 1000, "nio_delays": 1000, "nio_hidden": 4096,
                    "encoder_hidden": 4096, "decoder_hidden": 4096, "classifier_hidden": 4096}
PROTOCOL_FIELDS = ("frame_period_s", "frame_stride", "history_steps", "future_steps", "min_lane_dwell_s",
                   "intention_horizon_s", "heading_window_s", "max_gap_rate_mps", "train_fraction",
                   "validation_fraction", "split_seed", "highway")
HIGHWAY_FIELDS = ("lane_count", "lane_width_m", "first_lane_center_y_m", "reference_y_m")
FLOAT_MAX = 3.4028234663852886e38


class ModelFileError(ValueError):
    """A model file (or content) the toolkit would refuse; the message names the file and the field."""

    def __init__(self, path, message):
        super().__init__(f"{path}: {message}")
        self.path = path


def checksum(data):
    """16 lower-case hex digits of FNV-1a 64 (the project's offset basis) of ``data`` (bytes)."""
    h = FNV_OFFSET
    for byte in data:
        h ^= byte
        h = (h * FNV_PRIME) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def raw_member(text, key):
    """The bytes of the top-level member ``key`` of the JSON object ``text`` (bytes) as they stand
    in the file, or None. ``text`` must be valid JSON (the same scan as the C++ RawMemberText)."""
    n = len(text)
    i = 0
    ws = b" \t\r\n"

    def skip_ws(i):
        while i < n and text[i] in ws:
            i += 1
        return i

    def skip_string(i):  # at the opening quote; returns the index after the closing one
        i += 1
        while i < n and text[i] != 0x22:
            if text[i] == 0x5C:
                i += 1
            i += 1
        return i + 1

    def skip_value(i):
        if text[i] == 0x22:
            return skip_string(i)
        if text[i] not in b"{[":
            while i < n and text[i] not in b",}] \t\r\n":
                i += 1
            return i
        depth = 0
        while i < n:
            c = text[i]
            if c == 0x22:
                i = skip_string(i)
                continue
            i += 1
            if c in b"{[":
                depth += 1
            elif c in b"}]":
                depth -= 1
                if depth == 0:
                    return i
        return i

    i = skip_ws(i)
    if i >= n or text[i] != 0x7B:
        return None
    i += 1
    while True:
        i = skip_ws(i)
        if i >= n or text[i] != 0x22:
            return None
        begin = i + 1
        i = skip_string(i)
        name = text[begin:i - 1]
        i = skip_ws(i)
        if i >= n or text[i] != 0x3A:
            return None
        i = skip_ws(i + 1)
        value_begin = i
        i = skip_value(i)
        if name == key.encode("utf-8"):
            return text[value_begin:i]
        i = skip_ws(i)
        if i >= n or text[i] != 0x2C:
            return None
        i += 1


def parameter_layout(kind, architecture):
    """The weight blocks a model of ``kind`` needs, in file order: [(name, rows, cols)].

    An LSTM layer's W is 4H x (H + I): rows the gates in the order f, i, a (candidate), o, columns
    the recurrent part (h_{t-1}, H columns) then the input part (I columns); b is 4H x 1. A dense
    layer's W is out x in. The decoder's input is the encoder's last state (plus, for the intention
    model, the three class probabilities keep, left, right)."""
    a = architecture
    if kind == PLANNER_KIND:
        h, out = a["hidden"], 2 * a["profile_points"] + 1
        return [("planner.lstm.W", 4 * h, h + a["features"]), ("planner.lstm.b", 4 * h, 1),
                ("planner.output.W", out, h), ("planner.output.b", out, 1)]
    F, N = a["features"], a["future_steps"]
    if kind == "nio":
        d, h = a["nio_delays"], a["nio_hidden"]
        return [("nio.hidden.W", h, F * d), ("nio.hidden.b", h, 1), ("nio.output.W", 2 * N, h), ("nio.output.b", 2 * N, 1)]
    if kind == "social":
        he, hn, hd = a["encoder_hidden"], a["neighbour_hidden"], a["decoder_hidden"]
        return [("social.encoder.W", 4 * he, he + F), ("social.encoder.b", 4 * he, 1),
                ("social.neighbour.W", 4 * hn, hn + NEIGHBOUR_FEATURES), ("social.neighbour.b", 4 * hn, 1),
                ("social.decoder.W", 4 * hd, hd + he + hn * (NEIGHBOUR_SLOTS if a["neighbour_pooling"] == "concat" else 1)),
                ("social.decoder.b", 4 * hd, 1),
                ("social.output.W", 2, hd), ("social.output.b", 2, 1)]
    blocks = []
    condition = 0
    if kind == "intention":
        c = a["classifier_hidden"]
        blocks += [("classifier.lstm.W", 4 * c, c + F), ("classifier.lstm.b", 4 * c, 1),
                   ("classifier.output.W", INTENTION_CLASSES, c), ("classifier.output.b", INTENTION_CLASSES, 1)]
        condition = INTENTION_CLASSES
    he, hd = a["encoder_hidden"], a["decoder_hidden"]
    blocks += [("encoder.W", 4 * he, he + F), ("encoder.b", 4 * he, 1),
               ("decoder.W", 4 * hd, hd + he + condition), ("decoder.b", 4 * hd, 1),
               ("output.W", 2, hd), ("output.b", 2, 1)]
    return blocks


def _field(obj, key, where, path):
    if not isinstance(obj, dict):
        raise ModelFileError(path, f"malformed model file: {where} is not an object")
    if key not in obj:
        raise ModelFileError(path, f"malformed model file: missing field '{where}.{key}'")
    return obj[key]


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _validate_protocol(p, path):
    """ProtocolOptions::Validate and HighwayParameters::Validate (src/prediction/dataset.cpp, src/core/highway.cpp)."""
    def bad(key, why):
        raise ModelFileError(path, f"model file has an invalid architecture: protocol.{key} {why}")

    def number(key, obj=p):
        v = obj[key]
        if not _is_number(v) or not math.isfinite(v):
            bad(key, f"must be a finite number, got {v!r}")
        return v
    for key, lo in (("frame_stride", 1), ("history_steps", 2), ("future_steps", 1)):
        if not _is_int(p[key]) or p[key] < lo:
            bad(key, f"must be an integer of at least {lo}, got {p[key]!r}")
    for key in ("frame_period_s", "intention_horizon_s", "heading_window_s", "max_gap_rate_mps"):
        if not number(key) > 0:
            bad(key, "must be positive")
    if number("min_lane_dwell_s") < 0:
        bad("min_lane_dwell_s", "must not be negative")
    if not 0.0 <= number("train_fraction") <= 1.0:
        bad("train_fraction", "must be in [0, 1]")
    if not 0.0 <= number("validation_fraction") <= 1.0 - p["train_fraction"]:
        bad("validation_fraction", "must be in [0, 1 - train_fraction]")
    if not _is_int(p["split_seed"]) or not 0 <= p["split_seed"] < 2 ** 64:
        bad("split_seed", "must be an unsigned 64-bit integer")
    h = p["highway"]
    if not _is_int(h["lane_count"]) or not 1 <= h["lane_count"] <= 20:
        bad("highway.lane_count", f"must be in [1, 20], got {h['lane_count']!r}")
    if not number("lane_width_m", h) > 0:
        bad("highway.lane_width_m", "must be positive")
    number("first_lane_center_y_m", h)
    number("reference_y_m", h)


def _validate_blocks(content, kind, arch, path):
    blocks = _field(content, "parameters", "content", path)
    layout = parameter_layout(kind, arch)
    if not isinstance(blocks, list) or len(blocks) != len(layout):
        count = len(blocks) if isinstance(blocks, list) else 0
        raise ModelFileError(path, f"model has {count} weight blocks, its architecture needs {len(layout)}")
    for k, ((want, rows, cols), block) in enumerate(zip(layout, blocks)):
        got = _field(block, "name", f"parameters[{k}]", path)
        if got != want or _field(block, "rows", f"parameters[{k}]", path) != rows or \
                _field(block, "cols", f"parameters[{k}]", path) != cols:
            raise ModelFileError(path, f"weight block {k} ('{got}') does not match the architecture ('{want}' {rows}x{cols})")
        values = _field(block, "values", f"parameters[{k}]", path)
        if not isinstance(values, list) or len(values) != rows * cols:
            raise ModelFileError(path, f"weight block '{want}' has the wrong number of values")
        for i, v in enumerate(values):
            if not (_is_number(v) and abs(v) <= FLOAT_MAX):
                raise ModelFileError(path, f"weight block '{want}' value {i} is not a finite float")


def _validate_planner(content, path):
    """The checks of LoadLstmLaneChangePlanner (src/planning/lstm_lane_change_planner.cpp)."""
    arch = _field(content, "architecture", "content", path)
    for key, lo, hi in (("window_steps", 1, 1000), ("profile_points", 2, 1000), ("hidden", 1, 4096)):
        v = _field(arch, key, "architecture", path)
        if not _is_int(v) or not lo <= v <= hi:
            raise ModelFileError(path, f"lane-change planner model has invalid settings: architecture.{key} must be in [{lo}, {hi}]")
    if _field(arch, "features", "architecture", path) != PLANNER_FEATURES:
        raise ModelFileError(path, f"architecture.features must be {PLANNER_FEATURES} "
                                   "(a file of 8 predates the target lane's inputs: train it again)")
    norm = _field(content, "normalisation", "content", path)
    outputs = 2 * arch["profile_points"] + 1
    for key, size in (("input_mean", PLANNER_FEATURES), ("input_std", PLANNER_FEATURES), ("output_mean", outputs),
                      ("output_std", outputs)):
        v = _field(norm, key, "normalisation", path)
        if not isinstance(v, list) or len(v) != size or not all(_is_number(x) and math.isfinite(x) for x in v):
            raise ModelFileError(path, f"normalisation.{key} must be {size} finite numbers")
        if key.endswith("std") and not all(x > 0 for x in v):
            raise ModelFileError(path, f"normalisation.{key} must be positive")
    used = _field(norm, "input_used", "normalisation", path)
    if not isinstance(used, list) or len(used) != PLANNER_FEATURES or not all(isinstance(u, bool) for u in used):
        raise ModelFileError(path, f"normalisation.input_used must be an array of {PLANNER_FEATURES} booleans")
    for key in ("name", "safety", "duration_s", "training", "metrics"):
        _field(content, key, "content", path)
    _validate_blocks(content, PLANNER_KIND, arch, path)


def validate_content(content, path="<content>"):
    """Raises ModelFileError (naming ``path`` and the field) where the C++ loader would refuse ``content``."""
    if not isinstance(content, dict):
        raise ModelFileError(path, "malformed model file: content is not an object")
    if content.get("kind") == PLANNER_KIND:
        return _validate_planner(content, path)
    arch = _field(content, "architecture", "content", path)
    for key in ARCHITECTURE_INTS:
        v = _field(arch, key, "architecture", path)
        if not _is_int(v):
            raise ModelFileError(path, f"model file has an invalid architecture: architecture.{key} must be an integer, got {v!r}")
        if v < 1:
            raise ModelFileError(path, f"model file has an invalid architecture: architecture.{key} must be at least 1, got {v}")
        if key in ARCHITECTURE_MAX and v > ARCHITECTURE_MAX[key]:
            raise ModelFileError(path, f"model file has an invalid architecture: architecture.{key} must be at most "
                                       f"{ARCHITECTURE_MAX[key]}, got {v}")
    period = _field(arch, "period_s", "architecture", path)
    if not _is_number(period) or not period > 0 or not math.isfinite(period):
        raise ModelFileError(path, f"model file has an invalid architecture: architecture.period_s must be positive, got {period!r}")
    if arch["nio_delays"] > arch["history_steps"]:
        raise ModelFileError(path, "model file has an invalid architecture: architecture.nio_delays must not exceed history_steps")
    if arch["features"] != len(FEATURE_NAMES):
        raise ModelFileError(path, f"model file has an invalid architecture: architecture.features must be {len(FEATURE_NAMES)}")
    kind = _field(content, "kind", "content", path)
    if kind not in KINDS:
        raise ModelFileError(path, f"model file has an invalid architecture: model kind: unknown '{kind}' (nio, lstm, intention, social)")
    if kind == "social":  # ArchitectureOptions' neighbour fields, written for this kind only
        hn = _field(arch, "neighbour_hidden", "architecture", path)
        if not isinstance(hn, int) or isinstance(hn, bool) or not 1 <= hn <= 4096:
            raise ModelFileError(path, f"model file has an invalid architecture: architecture.neighbour_hidden must be in 1..4096, got {hn!r}")
        for key in ("neighbour_ahead_m", "neighbour_behind_m"):
            v = _field(arch, key, "architecture", path)
            if not _is_number(v) or not v > 0 or not math.isfinite(v):
                raise ModelFileError(path, f"model file has an invalid architecture: architecture.{key} must be positive, got {v!r}")
        pooling = _field(arch, "neighbour_pooling", "architecture", path)
        if pooling not in NEIGHBOUR_POOLINGS:
            raise ModelFileError(path, f"model file has an invalid architecture: architecture.neighbour_pooling must be concat or mean, got {pooling!r}")
        for key, want in (("neighbour_slots", NEIGHBOUR_SLOT_NAMES), ("neighbour_features", NEIGHBOUR_FEATURE_NAMES)):
            got = _field(arch, key, "architecture", path)
            if not isinstance(got, list) or tuple(got) != want:
                raise ModelFileError(path, f"model file has an invalid architecture: architecture.{key} must be {list(want)}, got {got!r}")
    name = _field(content, "name", "content", path)
    if not isinstance(name, str):
        raise ModelFileError(path, "malformed model file: content.name must be a string")
    protocol = _field(content, "protocol", "content", path)
    for key in PROTOCOL_FIELDS:
        _field(protocol, key, "protocol", path)
    for key in HIGHWAY_FIELDS:
        _field(protocol["highway"], key, "protocol.highway", path)
    _validate_protocol(protocol, path)
    norm = _field(content, "normalisation", "content", path)
    mean = _field(norm, "input_mean", "normalisation", path)
    std = _field(norm, "input_std", "normalisation", path)
    scale = _field(norm, "target_scale_m", "normalisation", path)
    if not isinstance(mean, list) or not isinstance(std, list) or len(mean) != arch["features"] or len(std) != arch["features"]:
        raise ModelFileError(path, "normalisation does not match the architecture's feature count")
    for i, (m, s) in enumerate(zip(mean, std)):
        if not (_is_number(s) and _is_number(m) and s > 0 and math.isfinite(s) and math.isfinite(m)):
            raise ModelFileError(path, f"normalisation.input_std[{i}] must be positive and finite (mean finite)")
    if not (_is_number(scale) and scale > 0 and math.isfinite(scale)):
        raise ModelFileError(path, "normalisation.target_scale_m must be positive and finite")
    _field(content, "training", "content", path)
    _field(content, "metrics", "content", path)
    _validate_blocks(content, kind, arch, path)


def read_model_file(path):
    """The validated ``content`` of the model file at ``path`` (a dict). Raises ModelFileError
    for what the C++ loader refuses: not JSON, another format or version, a checksum mismatch,
    a missing or invalid field, weights that do not fit the architecture."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        raise ModelFileError(path, f"cannot open model file ({e.strerror})") from None
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ModelFileError(path, f"corrupt model file (not valid JSON): {e}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ModelFileError(path, f"not a safelane prediction model (format is not '{FORMAT}')")
    version = _field(doc, "format_version", "file", path)
    if version != FORMAT_VERSION:
        raise ModelFileError(path, f"model format version {version} is not supported (this reader reads version {FORMAT_VERSION})")
    content = _field(doc, "content", "file", path)
    expected = _field(doc, "checksum_fnv1a64", "file", path)
    got = checksum(raw_member(raw, "content") or b"")
    # A file re-indented by hand is accepted when the checksum is that of nlohmann-json's compact
    # dump() of content; Python's compact serialisation equals it except for some doubles (see
    # docs/prediction.md), so that check is made on Python's text as the closest available.
    if got != expected and checksum(serialise_content(content)) != expected:
        raise ModelFileError(path, f"corrupt model file: checksum mismatch (expected {expected}, content gives {got})")
    validate_content(content, path)
    return content


def serialise_content(content):
    """``content`` as the bytes a model file holds: compact JSON, keys sorted, UTF-8 unescaped."""
    return json.dumps(content, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False).encode("utf-8")


def model_file_bytes(content):
    """The whole file for ``content``: its bytes, their checksum, the format and version (keys sorted, as SaveModel writes)."""
    text = serialise_content(content)
    return (b'{"checksum_fnv1a64":"' + checksum(text).encode("ascii") + b'","content":' + text +
            b',"format":"' + FORMAT.encode("ascii") + b'","format_version":' + str(FORMAT_VERSION).encode("ascii") + b"}\n")


def write_model_file(path, content):
    """Validates ``content`` and writes it as a model file at ``path`` atomically (a temporary
    file in the same folder, then a rename), as the C++ SaveModel does."""
    path = os.fspath(path)
    validate_content(content, path)
    data = model_file_bytes(content)
    tmp = f"{path}.tmp-{os.getpid()}"
    try:
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def compact_float(v):
    """A float32 weight as the shortest decimal of 9 significant digits that reads back to the
    same float (the C++ writer rounds through %.9g the same way)."""
    import struct
    f32 = struct.unpack("f", struct.pack("f", float(v)))[0]
    return float(f"{f32:.9g}")


def weight_block(content, name):
    """The values of the weight block ``name`` as a list of rows (the file stores them column-major)."""
    for block in content["parameters"]:
        if block["name"] == name:
            rows, cols, values = block["rows"], block["cols"], block["values"]
            return [[values[r + c * rows] for c in range(cols)] for r in range(rows)]
    raise KeyError(name)


def make_weight_block(name, matrix):
    """A weight block ``{"name", "rows", "cols", "values"}`` of a matrix given as a list of rows
    (or anything with ``tolist()``), the values column-major and rounded to float32 (compact_float)."""
    rows = matrix.tolist() if hasattr(matrix, "tolist") else matrix
    rows = [r if isinstance(r, list) else [r] for r in rows]
    n_rows, n_cols = len(rows), len(rows[0])
    values = [compact_float(rows[r][c]) for c in range(n_cols) for r in range(n_rows)]
    return {"name": name, "rows": n_rows, "cols": n_cols, "values": values}
