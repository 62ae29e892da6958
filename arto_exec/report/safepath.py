"""Paths named by a run log, a record or a manifest are data, not paths: resolve them only inside a given folder.

A relative name is accepted when it has no empty, ``.`` or ``..`` part, no backslash, drive or NUL, and when no
part of it on disk is a symbolic link; anything else raises ``UnsafePath``. Folder and run names made from IDs go
through ``safe_name``.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path, PurePosixPath

_NAME_CHARS = re.compile(r"[^A-Za-z0-9._-]+")


class UnsafePath(ValueError):
    """A name from a record would leave its folder, or goes through a symbolic link."""


def check_relative(name: object) -> PurePosixPath:
    """The name as a relative POSIX path, or UnsafePath."""
    if not isinstance(name, str) or not name:
        raise UnsafePath(f"{name!r} is not a file name")
    if "\0" in name or "\\" in name or (len(name) > 1 and name[1] == ":"):
        raise UnsafePath(f"{name!r} is not a portable relative path")
    if name.startswith("/"):
        raise UnsafePath(f"{name!r} is an absolute path")
    parts = name.split("/")
    if any(p in ("", ".", "..") for p in parts):
        raise UnsafePath(f"{name!r} has an empty, '.' or '..' part")
    return PurePosixPath(name)


def resolve_inside(base: Path, name: object, *, must_exist: bool = True) -> Path:
    """``base / name`` after checking that it stays in ``base`` and crosses no symbolic link.

    With ``must_exist`` the target must be a regular file.
    """
    rel = check_relative(name)
    path = Path(base)
    for i, part in enumerate(rel.parts):
        path = path / part
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            if must_exist:
                raise UnsafePath(f"{name!r} does not exist") from None
            return Path(base).joinpath(*rel.parts)
        if stat.S_ISLNK(st.st_mode):
            raise UnsafePath(f"{name!r} goes through a symbolic link")
        last = i == len(rel.parts) - 1
        if last and must_exist and not stat.S_ISREG(st.st_mode):
            raise UnsafePath(f"{name!r} is not a regular file")
        if not last and not stat.S_ISDIR(st.st_mode):
            raise UnsafePath(f"{name!r} does not name a file in a folder")
    return path


def relative_inside(base: Path, path: object) -> str:
    """A path a validator or the sequencer wrote (absolute, or relative to ``base``) as a name relative to ``base``.

    Absolute paths are accepted only when they lie lexically inside ``base``; the result is then checked like any
    other name.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise UnsafePath(f"{path!r} is not a file name")
    p = Path(path)
    if p.is_absolute():
        try:
            p = p.relative_to(Path(base).absolute())
        except ValueError:
            raise UnsafePath(f"{str(path)!r} lies outside the run folder") from None
    name = p.as_posix()
    resolve_inside(base, name)
    return name


def safe_name(text: object, *, max_len: int = 64, default: str = "unnamed") -> str:
    """A file-name-safe rendering of an ID: ``[A-Za-z0-9._-]`` only, no leading dot, bounded length."""
    out = _NAME_CHARS.sub("-", str(text or "")).strip(".-")[:max_len]
    return out or default


def walk_files(base: Path) -> tuple[list[str], list[str]]:
    """Regular files under ``base`` (relative POSIX names, sorted) and the entries that are neither files nor
    folders (symbolic links, devices, ...), which no archived run may hold."""
    files: list[str] = []
    odd: list[str] = []
    for root, dirs, names in os.walk(base, followlinks=False):
        rel_root = Path(root).relative_to(base)
        for d in list(dirs):
            if os.path.islink(os.path.join(root, d)):
                dirs.remove(d)
                odd.append((rel_root / d).as_posix())
        for n in names:
            full = os.path.join(root, n)
            rel = (rel_root / n).as_posix()
            if stat.S_ISREG(os.lstat(full).st_mode):
                files.append(rel)
            else:
                odd.append(rel)
    return sorted(files), sorted(odd)
