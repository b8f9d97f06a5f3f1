"""Reading the files the programs are handed (configs, parameter and state files,
coefficient tables, SITL scenarios, signing keys) so that no file can hang, crash or
exhaust the reader, with one-line errors (no numpy).

A file is read only if it is a regular file: it is opened non-blocking, so a FIFO
(whose open() would wait for a writer for ever) or a device is refused at once. At most
MAX_FILE_BYTES are read. YAML must be UTF-8 and may not use aliases (``*name``): a few
hundred bytes of nested aliases expand to gigabytes (a "billion laughs"), and nothing
here needs them.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

import yaml

#: The largest file read (bytes). The largest shipped table is ~30 kB.
MAX_FILE_BYTES = 8 * 1024 * 1024
#: What a file that is not a regular file is, by its type (for the message).
FILE_KINDS = ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
              (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))
#: read_yaml(..., missing=...) without a value for a missing file: it is an error.
MUST_EXIST = object()


class UnusableFile(OSError):
    """A file that is there but must not be read (not a regular file, too large);
    ``strerror`` says why."""

    def __init__(self, why: str) -> None:
        super().__init__(0, why)


def read_regular(path: str | Path, max_bytes: int = MAX_FILE_BYTES) -> tuple[bytes, os.stat_result]:
    """(content, status) of a regular file: at most ``max_bytes`` + 1 bytes, so a caller can
    tell a file that is too long. OSError if it cannot be opened or read; UnusableFile
    (an OSError) if it is not a regular file. Never blocks on a FIFO."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = next((name for test, name in FILE_KINDS if test(info.st_mode)), "a special file")
            raise UnusableFile(f"not a regular file ({kind})")
        chunks, size = [], 0
        while size <= max_bytes:
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        return b"".join(chunks), info
    finally:
        os.close(fd)


#: libyaml's loader when PyYAML was built with it (about 6x faster on the 200 kB coefficient tables).
SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def load_without_aliases(text: str) -> Any:
    """yaml.safe_load, refusing any alias (*name): a billion-laughs document is refused on its first
    alias, before anything is expanded (anchors alone are harmless)."""
    # an alias needs its '*' indicator: a text without one (the coefficient tables) skips the scan,
    # which costs half as much again as the load itself (0.18 s on Table B.8's 200 kB)
    for event in yaml.parse(text, Loader=SAFE_LOADER) if "*" in text else ():
        if isinstance(event, yaml.AliasEvent):
            raise yaml.composer.ComposerError(None, None, "aliases (*name) are not allowed", event.start_mark)
    return yaml.load(text, Loader=SAFE_LOADER)  # noqa: S506 (a safe loader)


def read_yaml(path: str | Path, error: type[Exception], missing: Any = MUST_EXIST) -> Any:
    """The parsed document; ``error("<path>: <where>: <what>")`` when it cannot be read or
    parsed. ``missing``: what a file that does not exist gives (by default it is an error)."""
    try:
        data, _ = read_regular(path)
    except FileNotFoundError as failure:
        if missing is not MUST_EXIST:
            return missing
        raise error(f"{path}: cannot read: {failure.strerror or failure}") from None
    except OSError as failure:
        raise error(f"{path}: cannot read: {failure.strerror or failure}") from None
    if len(data) > MAX_FILE_BYTES:
        raise error(f"{path}: cannot read: larger than {MAX_FILE_BYTES} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as failure:
        line = data.count(b"\n", 0, failure.start) + 1
        raise error(f"{path}: line {line}: not UTF-8 text (byte {data[failure.start]:#04x})") from None
    try:
        return load_without_aliases(text)
    except yaml.YAMLError as failure:
        mark = getattr(failure, "problem_mark", None)
        at = f"line {mark.line + 1}" if mark is not None else "file"
        what = " ".join(str(getattr(failure, "problem", None) or failure).split())  # PyYAML's text spans lines
        raise error(f"{path}: {at}: not valid YAML ({what})") from None
