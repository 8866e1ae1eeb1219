"""Results as pandas tables (pandas is optional: imported when a table is asked for)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from setnmpc.errors import require_optional

if TYPE_CHECKING:
    from ._log import ClosedLoopLog
    from ._result import CampaignResult


def _columns(prefix: str, values: Sequence[Any], length: int) -> dict[str, np.ndarray]:
    """``prefix_i`` columns of a per-step list of vectors, NaN-padded to ``length`` rows."""
    if not len(values):
        return {}
    arr = np.asarray([np.ravel(np.asarray(v, dtype=float)) for v in values])
    out = np.full((length, arr.shape[1]), np.nan)
    out[:len(arr)] = arr[:length]
    return {f"{prefix}_{i}": out[:, i] for i in range(arr.shape[1])}


def _column(values: Sequence[Any], length: int, fill: object = np.nan) -> np.ndarray:
    out = np.full(length, fill, dtype=object if fill is None else float)
    out[:min(len(values), length)] = list(values)[:length]
    return out


def log_frame(log: ClosedLoopLog) -> Any:
    """One row per time ``k = 0..K`` of a run (see :meth:`ClosedLoopLog.to_pandas`)."""
    pd: Any = require_optional("pandas", "pandas", "ClosedLoopLog.to_pandas")
    length = len(log.true_states)
    data: dict[str, Any] = {}
    data.update(_columns("state", log.true_states, length))
    data.update(_columns("center", log.centers, length))
    data.update(_columns("sigma", [np.sqrt(np.clip(np.diag(c), 0.0, None)) for c in log.covs],
                         length))
    data.update(_columns("half_width",
                         [np.sqrt(np.clip(np.diag(x), 0.0, None)) for x in log.shapes], length))
    data.update(_columns("input", log.inputs, length))
    data.update(_columns("true_bias", log.true_bias, length))
    data.update(_columns("bias_estimate", [c for c, _ in log.bias_estimates], length))
    data.update(_columns("bias_half_width", [h for _, h in log.bias_estimates], length))
    data["true_distance"] = _column(log.true_distances, length)
    data["normal_sigma"] = _column(log.normal_sigmas, length)
    data["contained"] = pd.array(_column(log.contained, length, None), dtype="boolean")
    data["measured"] = np.isin(np.arange(length), log.measured_steps)
    data["plan_seconds"] = _column(log.plan_seconds, length)
    frame = pd.DataFrame(data, index=pd.RangeIndex(length, name="k"))
    frame.attrs.update({"controller": log.controller, "scenario": log.scenario,
                        "seed": int(log.seed), "safety_distance": float(log.safety_distance),
                        "crashed": bool(log.crashed)})
    return frame


def campaign_frame(result: CampaignResult) -> Any:
    """One row per (seed, controller) of a campaign (see :meth:`CampaignResult.to_pandas`)."""
    pd: Any = require_optional("pandas", "pandas", "CampaignResult.to_pandas")
    frame = pd.DataFrame(result.rows)
    if len(frame):
        frame = frame.set_index(["seed", "controller"]).sort_index()
    frame.attrs.update({key: result.summary.get(key) for key in ("scenario", "runs", "seed")})
    return frame
