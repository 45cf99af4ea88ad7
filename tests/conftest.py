"""Shared test set-up: the offline G1 model and a private cache folder for robot tables."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_MENAGERIE = REPO.parent / "shared" / "menagerie"

if "MENAGERIE_ROOT" not in os.environ and SHARED_MENAGERIE.is_dir():
    os.environ["MENAGERIE_ROOT"] = str(SHARED_MENAGERIE)


@pytest.fixture(scope="session", autouse=True)
def _private_cache(tmp_path_factory: pytest.TempPathFactory):
    """Robot tables and lark tables are cached per test session, never in the user's cache."""
    previous = os.environ.get("GENHRL_CACHE_DIR")
    os.environ["GENHRL_CACHE_DIR"] = str(tmp_path_factory.mktemp("genhrl-cache"))
    yield
    if previous is None:
        os.environ.pop("GENHRL_CACHE_DIR", None)
    else:
        os.environ["GENHRL_CACHE_DIR"] = previous


requires_g1 = pytest.mark.skipif(
    not (Path(os.environ.get("MENAGERIE_ROOT", "/nonexistent")) / "unitree_g1").is_dir(),
    reason="the G1 model is not available offline (set MENAGERIE_ROOT)",
)
