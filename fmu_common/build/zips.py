"""Zip archives whose bytes depend on their contents only, so the same commit builds the same .fmu and .ssp.

A plain `zipfile` archive stamps every entry with the build time (or a source file's mtime), takes the
permissions of the process's umask and keeps the order in which the files were found (pythonfmu walks its
temporary folder with rglob, whose order is the file system's). Here every entry gets one fixed date, one
mode, and a fixed order: `modelDescription.xml` first (where an FMI host and a reader look first), then
every other name sorted.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import BinaryIO

FIXED_DATE = (1980, 1, 1, 0, 0, 0)     # the earliest date a zip entry can hold: no build time in an archive
FILE_MODE = 0o100644                   # a regular file, rw-r--r--
_UNIX = 3                              # "made by" system: Unix, so unzip applies FILE_MODE
FIRST = "modelDescription.xml"


def entry_order(names) -> list[str]:
    return sorted(names, key=lambda name: (name != FIRST, name))


def write_zip(target: Path | BinaryIO, files: dict[str, bytes]) -> None:
    """Write `files` (archive path -> bytes), deflated, as a reproducible archive."""
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as z:
        for name in entry_order(files):
            info = zipfile.ZipInfo(name, FIXED_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = _UNIX
            info.external_attr = FILE_MODE << 16
            z.writestr(info, files[name])
