import sys
from pathlib import Path

import pytest

# fake_episode.py and chromium.py sit next to the tests; make them importable as plain modules.
sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="module")
def app(request):
    """The real workbench on the browser test module's ``SERVE = (source[, method[, config]])``."""
    from chromium import serving

    with serving(*request.module.SERVE) as app:
        yield app


@pytest.fixture(scope="module")
def page(app, tmp_path_factory):
    """The module's ``app`` open in headless Chromium (tests/ui/chromium.py)."""
    from chromium import chromium_page

    with chromium_page(app.url, tmp_path_factory.mktemp("chromium-profile")) as pg:
        yield pg
