"""Preview gains files: the seed's layout (section 2.7.3) and JSON.

Every malformed file raises :class:`~mpcwalk.errors.GainsFileError`: text that is not numbers, a
wrong count, NaN or infinite values, a zero or infinite period, binary content, or a file far
larger than any gains file.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..errors import GainsFileError, ParameterError
from ..params import GRAVITY, samples_in
from .preview import PreviewGains


def gains_to_ini(gains: PreviewGains) -> str:
    """The seed's parameter file: height, period, preview time, ``Kx``, ``Ks``, ``F_1..F_N``."""
    lines = [
        repr(gains.com_height),
        repr(gains.sampling_period),
        repr(gains.preview_time),
        " ".join(repr(float(v)) for v in gains.kx),
        repr(gains.ks),
        " ".join(repr(float(v)) for v in gains.f),
    ]
    return "\n".join(lines) + "\n"


def gains_to_json(gains: PreviewGains) -> str:
    """JSON with keys ``com_height, sampling_period, preview_time, gravity, kx, ks, f``."""
    return json.dumps(
        {
            "com_height": gains.com_height,
            "sampling_period": gains.sampling_period,
            "preview_time": gains.preview_time,
            "gravity": gains.gravity,
            "kx": [float(v) for v in gains.kx],
            "ks": gains.ks,
            "f": [float(v) for v in gains.f],
        },
        indent=1,
    )


def _numbers(line: str, what: str, count: int | None) -> list[float]:
    try:
        values = [float(token) for token in line.split()]
    except ValueError as error:
        raise GainsFileError(f"gains file: {what} must be numbers: {line.strip()!r}") from error
    if count is not None and len(values) != count:
        raise GainsFileError(f"gains file: {what} needs {count} number(s), found {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise GainsFileError(f"gains file: {what} must be finite")
    return values


def gains_from_ini(text: str, gravity: float = GRAVITY) -> PreviewGains:
    """Read the seed's layout (see :func:`gains_to_ini`); raise :class:`GainsFileError` if malformed."""
    lines = [line for line in text.splitlines() if line.strip()]
    names = ("ZMP height", "sampling period", "preview time", "Kx_0 Kx_1 Kx_2", "Ks", "F_1 ... F_N")
    if len(lines) != len(names):
        raise GainsFileError(
            f"gains file: expected {len(names)} non-empty lines ({', '.join(names)}), found {len(lines)}"
        )
    (height,), (period,), (preview,) = (_numbers(lines[i], names[i], 1) for i in range(3))
    kx = _numbers(lines[3], names[3], 3)
    (ks,) = _numbers(lines[4], names[4], 1)
    try:
        count = samples_in("preview_time", preview, period)
        f = _numbers(lines[5], names[5], count)
        return PreviewGains(height, period, preview, gravity, np.array(kx), ks, np.array(f))
    except ParameterError as error:
        raise GainsFileError(f"gains file: {error}") from error


def gains_from_json(text: str) -> PreviewGains:
    """Read the JSON layout of :func:`gains_to_json`."""
    try:
        data = json.loads(text)
        gains = PreviewGains(
            float(data["com_height"]), float(data["sampling_period"]), float(data["preview_time"]),
            float(data.get("gravity", GRAVITY)), np.asarray(data["kx"], dtype=float),
            float(data["ks"]), np.asarray(data["f"], dtype=float),
        )
    except ParameterError as error:
        raise GainsFileError(f"gains file: {error}") from error
    except (KeyError, TypeError, ValueError) as error:
        raise GainsFileError(f"gains file: malformed JSON ({error})") from error
    try:
        count = samples_in("preview_time", gains.preview_time, gains.sampling_period)
    except ParameterError as error:
        raise GainsFileError(f"gains file: {error}") from error
    if len(gains.f) != count:
        raise GainsFileError("gains file: f must hold preview_time / sampling_period numbers")
    return gains


#: Largest gains file read [bytes] (10 s of preview at 0.1 ms is 100,000 gains, about 2.5 MB).
MAX_GAINS_FILE_BYTES = 8_000_000


def save_gains(gains: PreviewGains, path: str | Path) -> None:
    """Write gains to ``path`` (JSON if it ends in ``.json``, else the seed's layout)."""
    path = Path(path)
    path.write_text(gains_to_json(gains) if path.suffix == ".json" else gains_to_ini(gains))


def load_gains(
    path: str | Path,
    com_height: float | None = None,
    sampling_period: float | None = None,
    preview_time: float | None = None,
) -> PreviewGains:
    """Read gains from ``path``; if parameters are given, raise unless the file's header matches."""
    path = Path(path)
    with open(path, "rb") as stream:
        data = stream.read(MAX_GAINS_FILE_BYTES + 1)
    if len(data) > MAX_GAINS_FILE_BYTES:
        raise GainsFileError(f"{path}: larger than {MAX_GAINS_FILE_BYTES} bytes; not a gains file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise GainsFileError(f"{path}: not a text file ({error.reason} at byte {error.start})") from None
    gains = gains_from_json(text) if path.suffix == ".json" else gains_from_ini(text)
    if None not in (com_height, sampling_period, preview_time):
        gains.check_matches(com_height, sampling_period, preview_time)  # type: ignore[arg-type]
    return gains
