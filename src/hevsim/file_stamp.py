"""What says a file has changed, for the caches of cycles, vehicles and tables."""

from __future__ import annotations

import os
from pathlib import Path


def file_stamp(path: Path | str) -> tuple[int, int, int]:
    """(modification time ns, size, inode): a file rewritten within one tick of a coarse
    file-system clock still shows as changed if its size or its inode did (a replaced file
    has a new inode). Raises OSError for a file that cannot be read. (``os.stat``: a ``Path``
    made for each would cost a loaded vehicle's every run a tenth of a millisecond.)"""
    status = os.stat(path)
    return status.st_mtime_ns, status.st_size, status.st_ino
