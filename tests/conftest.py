"""Fixtures for every test."""

import os

import pytest


@pytest.fixture(autouse=True)
def _restore_tqdm_disable():
    """A study's ``--no-progress`` sets ``TQDM_DISABLE`` in ``os.environ`` for the rest of
    the process (so that its worker processes see it); a test that runs a study in
    process must not silence the progress bars of the tests after it."""
    before = os.environ.get("TQDM_DISABLE")
    yield
    if before is None:
        os.environ.pop("TQDM_DISABLE", None)
    else:
        os.environ["TQDM_DISABLE"] = before
