"""Taking a file the page uploaded: its name and bytes, size-checked, and not kept.

viser stores the last upload's bytes in the button's handle until the next upload, so
each upload button would hold one file (up to the file-size limit) for the life of the
server. ``take_upload`` hands the bytes over and leaves an empty file in their place.
"""

from __future__ import annotations

from viser import UploadedFile

from workbench.limits import check_file_size


def take_upload(button, default_label: str) -> tuple[str, bytes]:
    """``(label, content)`` of ``button``'s upload, InputError if it is over the file-size
    limit; afterwards the handle no longer references the bytes."""
    upload = button.value
    label = (upload.name or default_label)[:80]
    # The public setter would send the value to every tab and call on_upload again.
    button._impl.value = UploadedFile(name=upload.name, content=b"")
    check_file_size(len(upload.content), label)
    return label, upload.content
