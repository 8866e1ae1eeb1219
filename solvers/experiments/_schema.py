"""The schema of ``campaign.json`` and how a folder written before a field existed reads.

A ``campaign.json`` record holds ``schema`` (:data:`SCHEMA_VERSION`), ``name``,
``factory``, ``parameters`` (every field of the scenario's parameter dataclass) and
``settings`` (every :class:`~solvers.experiments.ClosedLoopSettings` field). Fields
are added over time; a folder written before a field existed does not record it.
:data:`LEGACY_DEFAULTS` says, per field, the value its runs were simulated with
(what the code did before the field existed). :func:`upgrade_record` fills those in,
so that a folder whose missing fields had that value reads as the record of today,
and one where they did not is refused naming the field.

Adding a field to a scenario's parameters or to the settings: give it a default
that reproduces the old behaviour where possible, and add one entry
``(section, field): value`` here (``value`` = the behaviour before the field).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

#: Version of the ``campaign.json`` layout; records without ``schema`` are version 0.
SCHEMA_VERSION = 1

#: ``(section, field)``: the value a record that lacks the field was simulated with.
LEGACY_DEFAULTS: dict[tuple[str, str], object] = {
    # walking robot: before landmark offsets and bias profiles the landmarks sat
    # where the map said and the bias jumped (docs/results/campaign-paper, -harsh)
    ("parameters", "landmark_offset_bound"): 0.0,
    ("parameters", "bias_profile"): "jumping",
    # before structured mean sets every bias was a new bounded value per step and
    # every landmark offset a new bounded error per update (the ellipsoidal filter's
    # model); the drift profile did not exist
    ("parameters", "bias_model"): "per-step",
    ("parameters", "landmark_model"): "per-update",
    ("parameters", "drift_period"): 240,
    # before learned constants the structured filter carried every constant at its bound
    ("parameters", "learn_constants"): False,
    ("parameters", "steering_model"): "per-step",
    # before move blocking every step of the horizon was its own decision
    ("parameters", "blocks"): None,
    # before the multi-stage controller (campaign-paper, -harsh, -corridor): its
    # knobs act on no other controller
    ("settings", "multistage_kappa"): 2.0,
    ("settings", "robust_horizon"): 1,
    ("settings", "multistage_aggregate"): "mean",
    # before the planner carried the structured filter's error states it re-drew every
    # systematic error from its bound at each predicted step
    ("settings", "plan_error_states"): False,
}

#: Sections of a record that hold fields.
SECTIONS = ("parameters", "settings")


def record_schema(record: Mapping[str, Any]) -> int:
    """The schema version of a ``campaign.json`` record (``0`` when it has none)."""
    version = record.get("schema", 0)
    return version if isinstance(version, int) and not isinstance(version, bool) else -1


def upgrade_record(old: Mapping[str, Any], fields: Mapping[str, Iterable[str]]
                   ) -> tuple[dict[str, Any], list[str]]:
    """``old`` with every field of ``fields`` it lacks filled from :data:`LEGACY_DEFAULTS`.

    Parameters
    ----------
    old : mapping
        A ``campaign.json`` record of any schema version.
    fields : mapping
        Per section (``"parameters"``, ``"settings"``), the fields a record of today has.

    Returns
    -------
    record : dict
        The upgraded record, ``schema`` set to :data:`SCHEMA_VERSION`.
    unknown : list of str
        ``"section.field"`` for each field ``old`` lacks that has no legacy default
        (the folder cannot say what its runs used).
    """
    record: dict[str, Any] = {**old, "schema": SCHEMA_VERSION}
    unknown = []
    for section in SECTIONS:
        have = dict(old.get(section) or {})
        for name in fields.get(section, ()):
            if name in have:
                continue
            if (section, name) in LEGACY_DEFAULTS:
                have[name] = LEGACY_DEFAULTS[(section, name)]
            else:
                unknown.append(f"{section}.{name}")
        record[section] = have
    return record, unknown


def record_fields(record: Mapping[str, Any]) -> dict[str, list[str]]:
    """Per section, the fields a record has (what :func:`upgrade_record` fills to)."""
    return {section: list(record.get(section) or {}) for section in SECTIONS}


def differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """``"key: old -> new"`` for each field (and ``name``/``factory``) that differs."""
    diff = [f"{key}: {old.get(key)!r} -> {new.get(key)!r}" for key in ("name", "factory")
            if old.get(key) != new.get(key)]
    missing = object()
    for section in SECTIONS:
        a, b = old.get(section) or {}, new.get(section) or {}
        for key in dict.fromkeys([*b, *a]):
            va, vb = a.get(key, missing), b.get(key, missing)
            if va != vb:
                show = [("not recorded" if v is missing else repr(v)) for v in (va, vb)]
                diff.append(f"{section}.{key}: {show[0]} -> {show[1]}")
    return diff
