"""Every file the project writes goes through here: atomically, with ordinary permissions.

atomic_write puts the data in a hidden temporary file in the target's folder and renames it over the target
only once it is complete, so a failed or interrupted write leaves the old file (or none) and no temporary.
The temporary is created the way open() creates a file, mode 0666 & ~umask (0644 under umask 022);
tempfile.mkstemp would make every FMU, CSV and ROM 0600 whatever the umask.

OutputFolder groups several files that appear together or not at all (a run's CSV and plots): they are
written into a hidden folder inside the output folder and moved into place by commit(); discard() (or
leaving the with block without commit) removes them.
"""

from __future__ import annotations

import os
import secrets
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Union

Data = Union[bytes, str, Callable[[Path], object]]


def _temporary(folder: Path, name: str) -> Path:
    """A new empty hidden file in `folder`, created 0666 & ~umask (O_EXCL: never someone else's file)."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    for _ in range(100):
        tmp = folder / f".{name[:180]}.{secrets.token_hex(4)}.tmp"
        try:
            os.close(os.open(tmp, flags, 0o666))
        except FileExistsError:
            continue
        return tmp
    raise FileExistsError(f"{folder}: cannot create a temporary file for {name}")


def atomic_write(path: str | Path, data: Data, encoding: str = "utf-8") -> Path:
    """Write `data` (bytes, text, or a function that writes to the path it is given) to `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temporary(path.parent, path.name)
    try:
        if callable(data):
            data(tmp)
        else:
            tmp.write_bytes(data.encode(encoding) if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


class OutputFolder:
    """Files that land in `folder` together on commit(), or not at all.

    Write them into `staging` (a hidden folder inside `folder`, so the final rename stays on one file
    system). Creating an OutputFolder creates `folder` if needed and the staging folder, so an unusable
    output folder (a file, read-only, missing disk) fails here with OSError, before any work is done.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        # the folders made here, removed again by discard() if nothing was committed into them
        self._made = [p for p in (self.folder, *self.folder.parents) if not p.exists()]
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            self.staging = Path(tempfile.mkdtemp(prefix=".staging-", dir=self.folder))
        except BaseException:
            self._remove_made()
            raise

    def commit(self) -> list[Path]:
        """Move every staged file into the folder (replacing older ones); returns their final paths."""
        out = []
        for staged in sorted(self.staging.iterdir()):
            os.replace(staged, self.folder / staged.name)
            out.append(self.folder / staged.name)
        self._made = []
        self.discard()
        return out

    def discard(self) -> None:
        shutil.rmtree(self.staging, ignore_errors=True)
        self._remove_made()

    def _remove_made(self) -> None:
        for folder in self._made:  # innermost first; a folder someone else filled meanwhile stays
            try:
                folder.rmdir()
            except OSError:
                break
        self._made = []

    def __enter__(self) -> "OutputFolder":
        return self

    def __exit__(self, *exc) -> None:
        self.discard()
