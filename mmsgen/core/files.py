"""The files mmsgen reads and writes, under the threat model of docs/threat-model.md.

Model, scenario and sweep files are untrusted input: they are read only when they are regular
files of bounded size (:func:`read_bounded`). Output goes through :func:`write_files`: every file
is written under a unique temporary name and renamed into place (never half written, never
written through a symbolic link), and a file that mmsgen did not write is not replaced without
``force``: a small manifest in the directory records what mmsgen wrote and the hash it had. The
cache is trusted only after verification (:mod:`mmsgen.runtime.build`, :func:`private_directory`).
"""
from __future__ import annotations

import errno
import hashlib
import json
import os
import stat
import tempfile
from pathlib import Path

from mmsgen.core.errors import FileProblem

MANIFEST = ".mmsgen-manifest.json"
MAX_INPUT_BYTES = 1 << 20          # a model file is a few kilobytes; a megabyte is generous
MAX_MANIFEST_BYTES = 1 << 20


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def read_bounded(path, limit: int = MAX_INPUT_BYTES, follow: bool = True) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes, its size checked before it is read
    (a device, a FIFO or a directory is refused without reading from it)."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | (0 if follow else getattr(os, "O_NOFOLLOW", 0))
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise FileProblem(path, "is a symbolic link") from None
        raise FileProblem(path, f"cannot read file: {_reason(exc)}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise FileProblem(path, "not a regular file")
        if st.st_size > limit:
            raise FileProblem(path, f"file is {st.st_size:,} bytes, more than the {limit:,} accepted")
        chunks, size = [], 0
        while True:
            chunk = os.read(fd, min(1 << 16, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
            if size > limit:
                raise FileProblem(path, f"file grew past the {limit:,} bytes accepted while being read")
        return b"".join(chunks)
    except OSError as exc:
        raise FileProblem(path, f"cannot read file: {_reason(exc)}") from None
    finally:
        os.close(fd)


def private_directory(path) -> Path:
    """``path`` as a directory of the user's own that no one else can write to: created with mode
    0700 (parents too), refused when another user owns it or group or others may write to it; one
    of the user's own that others may only read is made 0700."""
    path = Path(path)
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = os.stat(path)
    except OSError as exc:
        raise FileProblem(f"cache directory {path}", f"{_reason(exc)} (set MMSGEN_CACHE to a directory of your own)") from None
    if not stat.S_ISDIR(st.st_mode):
        raise FileProblem(f"cache directory {path}", "not a directory (set MMSGEN_CACHE to a directory of your own)")
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        raise FileProblem(f"cache directory {path}", f"belongs to another user (uid {st.st_uid}); "
                          "set MMSGEN_CACHE to a directory of your own")
    if st.st_mode & 0o022:
        # what others could write there cannot be trusted, whoever owns the directory now
        raise FileProblem(f"cache directory {path}", f"others may write to it (mode {stat.S_IMODE(st.st_mode):04o}); "
                          "set MMSGEN_CACHE to a directory of your own")
    if st.st_mode & 0o077:
        try:                                   # one's own, readable by others: made private
            os.chmod(path, 0o700)
        except OSError as exc:
            raise FileProblem(f"cache directory {path}", f"cannot be made private ({_reason(exc)})") from None
    return path


def _write_temp(directory: Path, name: str, data: bytes) -> str:
    """``data`` in a new file of a unique name beside ``directory / name``, with the permissions a
    plain write would give it; returns its path (the caller renames or removes it)."""
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644 & ~_umask())
    except BaseException:
        _remove(tmp)
        raise
    return tmp


def _remove(path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def starts_with(path, marker: bytes) -> bool:
    """Whether the file at ``path`` begins with ``marker`` (how mmsgen knows a file it wrote before
    replacing it); a file that cannot be read does not."""
    try:
        with open(path, "rb") as f:
            return f.read(len(marker)) == marker
    except OSError:
        return False


def atomic_write(path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a unique temporary file in the same directory, renamed
    into place: a reader sees the old file or the new one, and a symbolic link at ``path`` is
    replaced, never followed. A path that cannot be written is a FileProblem naming it."""
    path = Path(path)
    tmp = None
    try:
        tmp = _write_temp(path.parent, path.name, data)
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None:
            _remove(tmp)
        raise FileProblem(path, f"cannot write: {_reason(exc)}") from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _manifest(directory: Path) -> dict:
    """name -> sha256 of the files mmsgen wrote in ``directory`` (empty when there is none or it
    cannot be trusted: a link, a special file, not JSON)."""
    try:
        data = json.loads(read_bounded(directory / MANIFEST, MAX_MANIFEST_BYTES, follow=False))
    except (FileProblem, ValueError):
        return {}
    files = data.get("files") if isinstance(data, dict) else None
    return {k: v for k, v in files.items() if isinstance(k, str) and isinstance(v, str)} if isinstance(files, dict) else {}


def _check_target(target: Path, data: bytes, written: dict, force: bool) -> None:
    """Refuse to replace what mmsgen did not write (unless ``force``) and what is not a file."""
    try:
        st = os.lstat(target)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise FileProblem(target, _reason(exc)) from None
    if stat.S_ISLNK(st.st_mode):
        if not force:
            raise FileProblem(target, "is a symbolic link: mmsgen does not write through links "
                              "(remove it, or --force to replace the link itself)")
        return
    if not stat.S_ISREG(st.st_mode):
        raise FileProblem(target, "exists and is not a regular file")
    if force:
        return
    try:
        current = sha256(read_bounded(target, 1 << 30, follow=False))
    except FileProblem:
        current = None
    if current == sha256(data):
        return                                  # the same bytes: nothing changes
    if target.name not in written:
        raise FileProblem(target, "exists and was not written by mmsgen (--force to overwrite it)")
    if written[target.name] != current:
        raise FileProblem(target, "was changed since mmsgen wrote it (--force to overwrite it)")


def write_files(directory, files: dict, force: bool = False) -> list[Path]:
    """Write ``files`` (name -> bytes) into ``directory``, all or none: every target is checked
    first (:func:`_check_target`), then each is written to a temporary name, and only when all are
    written are they renamed into place and the manifest updated. Every problem with a path is a
    :class:`FileProblem` naming it."""
    directory = Path(directory)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise FileProblem(directory, "exists and is not a directory") from None
    except OSError as exc:
        raise FileProblem(directory, f"cannot create directory: {_reason(exc)}") from None
    if not directory.is_dir():
        raise FileProblem(directory, "not a directory")
    written = _manifest(directory)
    for name, data in files.items():
        if "/" in name or name in ("", ".", "..", MANIFEST):
            raise FileProblem(directory, f"'{name}' is not a plain file name")
        _check_target(directory / name, data, written, force)
    temps = {}
    try:
        for name, data in files.items():
            temps[name] = _write_temp(directory, name, data)
        for name, tmp in temps.items():
            os.replace(tmp, directory / name)
            written[name] = sha256(files[name])
    except OSError as exc:
        raise FileProblem(directory, f"cannot write: {_reason(exc)}") from None
    finally:
        for tmp in temps.values():
            _remove(tmp)                        # those renamed into place are gone already
    atomic_write(directory / MANIFEST, (json.dumps({"written_by": "mmsgen", "files": dict(sorted(written.items()))},
                                                   indent=1) + "\n").encode())
    return [directory / name for name in files]


def cache_dir(*parts) -> Path:
    """The cache root (or a subdirectory of it), private to the user: created 0700, refused when
    another user owns it or others may write to it."""
    path = private_directory(Path(os.environ.get("MMSGEN_CACHE", Path.home() / ".cache" / "mmsgen")))
    for part in parts:
        path = private_directory(path / part)
    return path
