"""Test-wide settings: hypothesis runs derandomized so CI is reproducible; set
HYPOTHESIS_PROFILE=explore to search with fresh random examples (and more of them).
SB3's ``learn()`` without a custom logger makes an empty ``SB3-<date>`` folder in the
system's temp dir each time; ``SB3_LOGDIR`` keeps those inside pytest's own."""

import os

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, deadline=None, max_examples=300)
settings.register_profile("explore", max_examples=20000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(autouse=True, scope="session")
def _sb3_logs_in_pytest_tmp(tmp_path_factory: pytest.TempPathFactory) -> None:
    os.environ.setdefault("SB3_LOGDIR", str(tmp_path_factory.mktemp("sb3_logs")))
