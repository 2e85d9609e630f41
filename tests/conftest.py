"""For every test: the per-user state folder ($XDG_STATE_HOME: fcuemu's vehicle state, gcs's history)
is a temporary one, so no test ever reads or writes the user's home."""

import os

import pytest


@pytest.fixture(autouse=True, scope="session")
def _private_state_home(tmp_path_factory):
    old = os.environ.get("XDG_STATE_HOME")
    os.environ["XDG_STATE_HOME"] = str(tmp_path_factory.mktemp("xdg-state"))
    yield
    if old is None:
        os.environ.pop("XDG_STATE_HOME", None)
    else:
        os.environ["XDG_STATE_HOME"] = old
