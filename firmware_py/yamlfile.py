"""Reading the files the programs are handed (configs, parameter and state files,
coefficient tables, SITL scenarios, signing keys) so that no file can hang, crash or
exhaust the reader, with one-line errors (no numpy).

A file is read only if it is a regular file: it is opened non-blocking, so a FIFO
(whose open() would wait for a writer for ever) or a device is refused at once. At most
MAX_FILE_BYTES are read. YAML must be UTF-8 and may not use aliases (``*name``): a few
hundred bytes of nested aliases expand to gigabytes (a "billion laughs"), and nothing
here needs them.

A large document (the coefficient tables: 0.2-0.3 s of YAML, every service start) is kept,
parsed, in a cache folder (cache_dir) as JSON (a few milliseconds), under the SHA-256 of the
bytes just read and of the parser's version: what a file says is always what it holds now, an
edited file is parsed again. An entry that is damaged (its own digest does not match), not
ours, or unreadable is ignored and rewritten; one that cannot be written (a read-only or full
disk, no home) costs nothing but the parse. Only what JSON carries exactly (mappings with text
keys, lists, text, numbers, booleans, null) is kept; anything else is parsed each time.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
import time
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


#: Documents of at least this many bytes go through the cache (a 200 kB table: 0.2-0.3 s of YAML
#: against 5 ms of JSON); the small files (configs, parameters, state) are parsed each time.
CACHE_MIN_BYTES = 16 * 1024
#: Entries kept in the cache folder; writing one more removes the oldest.
CACHE_ENTRIES = 16
#: The first line of an entry: the format, then the key and the SHA-256 of the JSON that follows.
CACHE_FORMAT = "homing-yaml-cache/1"


def cache_dir() -> Path | None:
    """$CACHE_DIRECTORY (systemd's CacheDirectory=), else $XDG_CACHE_HOME/homing-controller, else
    ~/.cache/homing-controller; None without a home."""
    systemd = os.environ.get("CACHE_DIRECTORY")
    if systemd:
        return Path(systemd.split(":")[0])
    base = os.environ.get("XDG_CACHE_HOME")
    if not base:
        home = os.path.expanduser("~")
        if home == "~" or not os.path.isabs(home):
            return None
        base = os.path.join(home, ".cache")
    return Path(base) / "homing-controller"


def _cache_key(data: bytes) -> str:
    """The entry's name: the bytes read and everything that decides what they parse to."""
    digest = hashlib.sha256(f"{CACHE_FORMAT}\0{yaml.__version__}\0{SAFE_LOADER.__name__}\0".encode())
    digest.update(data)
    return digest.hexdigest()


def _json_exact(document: Any) -> bool:
    """Whether JSON gives back exactly ``document`` (types included)."""
    stack = [document]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            if not all(type(key) is str for key in item):
                return False
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
        elif item is not None and type(item) not in (str, int, float, bool):
            return False
    return True


def _cache_read(folder: Path, key: str) -> tuple[bool, Any]:
    """(True, document) from a sound entry of ours, else (False, None)."""
    try:
        data, info = read_regular(folder / key)
    except OSError:
        return False, None
    if info.st_uid != os.geteuid() or info.st_mode & 0o022:
        return False, None
    header, _, body = data.partition(b"\n")
    if header.decode("ascii", "replace") != f"{CACHE_FORMAT} {key} {hashlib.sha256(body).hexdigest()}":
        return False, None
    try:
        return True, json.loads(body)
    except ValueError:
        return False, None


def _cache_write(folder: Path, key: str, document: Any) -> None:
    """Write the entry atomically (a temporary file renamed into place); keep the newest CACHE_ENTRIES."""
    if not _json_exact(document):
        return
    try:
        body = json.dumps(document, separators=(",", ":")).encode("ascii")
    except (ValueError, TypeError):
        return
    header = f"{CACHE_FORMAT} {key} {hashlib.sha256(body).hexdigest()}\n".encode("ascii")
    temporary = folder / f".tmp-{os.getpid()}-{key[:16]}"
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o600)
        try:
            with os.fdopen(fd, "wb") as out:
                out.write(header + body)
            os.replace(temporary, folder / key)
        except BaseException:
            os.unlink(temporary)
            raise
        entries, abandoned = [], time.time() - 3600.0  # a temporary of a writer killed an hour ago
        for entry in os.scandir(folder):
            if len(entry.name) == 64:
                entries.append((entry.stat().st_mtime_ns, entry.path))
            elif entry.name.startswith(".tmp-") and entry.stat().st_mtime < abandoned:
                os.unlink(entry.path)
        for _, stale in sorted(entries)[:-CACHE_ENTRIES]:
            os.unlink(stale)
    except OSError:
        pass  # a read-only or full disk, a folder not ours, an entry removed by another process: parse next time


def parse_cached(data: bytes, text: str) -> Any:
    """load_without_aliases(text), through the cache for a large ``data`` (the bytes ``text`` decodes)."""
    folder = cache_dir() if len(data) >= CACHE_MIN_BYTES else None
    if folder is None:
        return load_without_aliases(text)
    key = _cache_key(data)
    found, document = _cache_read(folder, key)
    if found:
        return document
    document = load_without_aliases(text)  # a YAMLError is not cached: the file is refused each time
    _cache_write(folder, key, document)
    return document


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
        return parse_cached(data, text)
    except yaml.YAMLError as failure:
        mark = getattr(failure, "problem_mark", None)
        at = f"line {mark.line + 1}" if mark is not None else "file"
        what = " ".join(str(getattr(failure, "problem", None) or failure).split())  # PyYAML's text spans lines
        raise error(f"{path}: {at}: not valid YAML ({what})") from None
