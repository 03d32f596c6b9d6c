"""Files that a killed process never leaves half written: atomic replacement, JSON and JSON lines."""

from __future__ import annotations

import io
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


def atomic_write(path: str | Path, write: Callable[[io.BufferedWriter], object]) -> None:
    """Write ``path`` so that it holds either its old or its whole new content: ``write`` fills a
    temporary file in the same folder, which is flushed to disk and then moved over ``path``
    with ``os.replace``.

    :param path: the file
    :param write: writes the content into the binary file object it is given (its return value is unused)
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: str | Path, data: Any) -> None:
    """:param path: the file, replaced atomically
    :param data: JSON-serialisable content"""
    atomic_write(path, lambda f: f.write(json.dumps(data, indent=2).encode()))


def read_json(path: str | Path) -> Any:
    """:param path: a JSON file
    :return: its content"""
    return json.loads(Path(path).read_text())


def append_jsonl(path: str | Path, row: dict[str, Any]) -> None:
    """Append one JSON line (flushed to disk).

    :param path: the JSON-lines file (created if missing)
    :param row: JSON-serialisable mapping
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as f:
        f.write(json.dumps(row) + "\n")
        f.flush()
        os.fsync(f.fileno())


def read_jsonl(path: str | Path) -> list[dict[str, Any]]:
    """:param path: a JSON-lines file
    :return: its rows; none if the file is missing; a last line cut short by a kill is left out"""
    path = Path(path)
    if not path.is_file():
        return []
    lines = path.read_text().splitlines()
    rows = []
    for number, line in enumerate(lines, 1):
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            if number < len(lines):
                raise ValueError(f"{path}: line {number} is not JSON") from None
    return rows


def write_jsonl(path: str | Path, rows: list[dict[str, Any]]) -> None:
    """:param path: the JSON-lines file, replaced atomically
    :param rows: JSON-serialisable mappings"""
    atomic_write(path, lambda f: f.write("".join(json.dumps(row) + "\n" for row in rows).encode()))
