"""Every file the project writes goes through here: atomically, with ordinary permissions; and every
file a command or an FMU reads: bounded.

atomic_write puts the data in a hidden temporary file in the target's folder and renames it over the target
only once it is complete, so a failed or interrupted write leaves the old file (or none) and no temporary.
The temporary is created the way open() creates a file, mode 0666 & ~umask (0644 under umask 022);
tempfile.mkstemp would make every FMU, CSV and ROM 0600 whatever the umask.

OutputFolder groups several files that appear together or not at all (a run's CSV and plots): they are
written into a hidden folder inside the output folder and moved into place by commit(); discard() (or
leaving the with block without commit) removes them.

read_bounded reads a file a user named (a scenario, card deck, map, sweep spec) only if it is a regular
file and at most `limit` bytes long: a FIFO would block forever, /dev/zero or /dev/urandom would grow
without end, and neither can be interrupted by a signal while it is read. read_text and parse_toml add the
decoding and the TOML parse, with one-line errors (a 2,000-deep inline table is a RecursionError in
tomllib).
"""

from __future__ import annotations

import os
import secrets
import shutil
import stat
import tempfile
import tomllib
from pathlib import Path
from typing import Callable, Union

from fmu_common.errors import InputError

Data = Union[bytes, str, Callable[[Path], object]]

# bytes: the most a command reads of a scenario, card deck, connection map or sweep spec (the largest
# bundled text input, a vehicle file, is 12 KB; a deck of 1 MiB holds 13,000 cards)
MAX_TEXT_INPUT = 1 << 20

_NOT_REGULAR = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                (stat.S_ISSOCK, "a socket"))


def read_bounded(path: str | Path, limit: int, what: str, error: type[InputError] = InputError) -> bytes:
    """The bytes of the regular file `path`, at most `limit` of them; else `error` naming `what`.

    Opened without blocking (O_NONBLOCK: opening a FIFO waits for a writer otherwise), checked with fstat on
    the open file (not the name, which could change in between), read to at most limit + 1 bytes (a file
    that grows while it is read is still refused)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise error(f"{what}: no such file") from None
    except OSError as exc:
        raise error(f"{what}: cannot read it ({exc.strerror or exc})") from None
    try:
        info = os.fstat(fd)
        for test, kind in _NOT_REGULAR:
            if test(info.st_mode):
                raise error(f"{what}: is {kind}, not a regular file")
        if info.st_size > limit:
            raise error(f"{what}: {info.st_size} bytes; at most {limit} are read")
        chunks, total = [], 0
        while total <= limit:
            chunk = os.read(fd, min(limit + 1 - total, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    except OSError as exc:
        raise error(f"{what}: cannot read it ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if total > limit:
        raise error(f"{what}: longer than {limit} bytes (it grew while it was read)")
    return b"".join(chunks)


def read_text(path: str | Path, what: str, error: type[InputError] = InputError,
              limit: int = MAX_TEXT_INPUT) -> str:
    """read_bounded, decoded as UTF-8 (a binary file is `error` naming `what` and the byte offset)."""
    data = read_bounded(path, limit, what, error)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{what}: not UTF-8 text (byte {exc.start}: {data[exc.start]:02X}H)") from None


def parse_toml(text: str, what: str, error: type[InputError] = InputError) -> dict:
    """TOML `text` as a dict; `error` naming `what` if it is not valid TOML or nested too deeply."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what}: not valid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{what}: cannot be parsed: tables or arrays nested too deeply (the TOML reader "
                    f"recurses once per level)") from None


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
