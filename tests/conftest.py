import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402


@pytest.fixture(autouse=True, scope="session")
def _private_design_cache(tmp_path_factory):
    """The command line's design cache in a folder of this test session, not the user's."""
    import os

    old = os.environ.get("RIDEBANDS_CACHE")
    os.environ["RIDEBANDS_CACHE"] = str(tmp_path_factory.mktemp("design-cache"))
    yield
    if old is None:
        os.environ.pop("RIDEBANDS_CACHE", None)
    else:
        os.environ["RIDEBANDS_CACHE"] = old
