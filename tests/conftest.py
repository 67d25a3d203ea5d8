"""Shared test fixtures and paths."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
REFERENCE_JSON = SHARED / "data" / "sloshing_linear_reference.json"
"""Independent linear sloshing reference (shipped beside the repo as ../shared/data)."""
