"""The rows of a study on disk: one JSON-lines file per batch, written atomically.

``DIR/study.json`` holds the study's definition (method, inputs, outputs,
seed, design size, batch size, the chosen set); ``DIR/rows/batch_NNNNN.jsonl``
the rows of one batch, one line per sample::

    {"id": 17, "status": "ok", "x": [...], "outputs": {"creep_velocity_mm_s":
     {"status": "ok", "value": 0.58, "gradient": null, "attempts": 1,
      "message": ""}}}

A batch file is written under a temporary name and renamed, so it is either
complete or absent: an interrupted study leaves whole batches only, and
``--resume`` evaluates the batches that have no file.  Floats are written
with Python's shortest round-trip repr, so the rows read back bitwise.
"""

from __future__ import annotations

import json
from pathlib import Path

from tmeasy_sym import files
from tmeasy_sym.errors import ParameterError

ROWS = "rows"
MANIFEST = "study.json"


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename, at once:
    a study's batches stay on disk if the run is interrupted later
    (:func:`tmeasy_sym.files.atomic_write` with ``immediate=True``)."""
    with files.atomic_write(path, immediate=True) as handle:
        handle.write(text)


class Store:
    """The study directory ``--out``.

    Parameters
    ----------
    root : path
        The directory (created if missing).
    """

    def __init__(self, root) -> None:
        self.root = Path(root)
        self.rows = self.root / ROWS

    def prepare(self, manifest: dict, *, resume: bool) -> None:
        """Create the directory, or check that a resumed study is the same study.

        Raises
        ------
        ParameterError
            The directory cannot be written, holds another study, or holds
            rows of this one without ``resume``.
        """
        try:
            self.rows.mkdir(parents=True, exist_ok=True)
            probe = self.root / ".write-test"
            probe.write_text("", encoding="utf-8")
            probe.unlink()
        except OSError as err:
            raise ParameterError("--out", str(self.root), f"cannot be written: {err}") from None
        path = self.root / MANIFEST
        text = json.dumps(manifest, indent=1, sort_keys=True)
        if path.exists():
            old = json.loads(path.read_text(encoding="utf-8"))
            if old != json.loads(text):
                new = json.loads(text)
                changed = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
                raise ParameterError(
                    "--out", str(self.root), f"holds another study (differs in {changed})"
                )
            if self.done() and not resume:
                raise ParameterError(
                    "--out", str(self.root), "holds rows of this study: pass --resume"
                )
        elif resume:
            raise ParameterError("--resume", str(self.root), "holds no study to resume")
        atomic_write(path, text + "\n")

    def batch_path(self, index: int) -> Path:
        return self.rows / f"batch_{index:05d}.jsonl"

    def done(self) -> set[int]:
        """Indices of the batches on disk."""
        if not self.rows.is_dir():
            return set()
        return {int(p.stem.split("_")[1]) for p in self.rows.glob("batch_*.jsonl")}

    def write_batch(self, index: int, rows: list[dict]) -> None:
        """Write one batch's rows atomically."""
        lines = "".join(json.dumps(r, allow_nan=False) + "\n" for r in rows)
        atomic_write(self.batch_path(index), lines)

    def read_rows(self) -> list[dict]:
        """Every row on disk, sorted by sample id."""
        rows = []
        for path in sorted(self.rows.glob("batch_*.jsonl")):
            with path.open(encoding="utf-8") as handle:
                rows.extend(json.loads(line) for line in handle if line.strip())
        return sorted(rows, key=lambda r: r["id"])
