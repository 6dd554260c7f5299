"""An upload is handed over once: the button's handle keeps no copy of its bytes."""

import pytest
import viser

from workbench.errors import InputError
from workbench.ui.uploads import take_upload


@pytest.fixture
def button():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server.gui.add_upload_button("Upload")
    server.stop()


def _uploaded(button, name, content: bytes):
    button._impl.value = viser.UploadedFile(name=name, content=content)  # as viser stores a finished upload


def test_the_bytes_are_handed_over_and_the_handle_keeps_none(button):
    _uploaded(button, "tuned.toml", b"[pso]\nparticles = 4\n")
    assert take_upload(button, "uploaded config") == ("tuned.toml", b"[pso]\nparticles = 4\n")
    assert button.value.content == b"" and button.value.name == "tuned.toml"


def test_an_upload_over_the_size_limit_is_refused_and_not_kept(button, monkeypatch):
    monkeypatch.setenv("WORKBENCH_MAX_FILE_MB", "1")
    _uploaded(button, None, b"x" * (2 << 20))
    with pytest.raises(InputError, match="uploaded config: 2.0 MB, over the limit of 1 MB"):
        take_upload(button, "uploaded config")
    assert button.value.content == b""
