"""An output folder: the run folders of one campaign, its ``campaign.json`` and its lock."""

from __future__ import annotations

import time
from contextlib import contextmanager
from pathlib import Path

from granwall.runfolder import files
from granwall.runfolder.files import ANALYSIS, DamagedFile, RunFolderError, read_json, write_json  # noqa: F401 - ANALYSIS re-exported
from granwall.runfolder.folder import RunFolder

class Outdir:
    """``runs/<campaign>/``: one campaign's run folders (packings and motions)."""

    def __init__(self, path: Path | str):
        self.path = Path(path)

    def check(self, create: bool = False) -> "Outdir":
        """Refuse, in one line, an outdir that is a file, lies under a file, or cannot be written."""
        for parent in [self.path, *self.path.parents]:
            if parent.exists() and not parent.is_dir():
                raise RunFolderError(f"{self.path}: {parent} is a file, not a directory")
        if create:
            try:
                self.path.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise RunFolderError(f"{self.path}: cannot create the output folder ({exc.strerror})") from None
            probe = self.path / f".granwall.probe{time.time_ns()}"
            try:
                probe.write_text("")
                probe.unlink()
            except OSError as exc:
                raise RunFolderError(f"{self.path}: output folder not writable ({exc.strerror})") from None
        return self

    def folder(self, name: str) -> RunFolder:
        return RunFolder(self.path / name)

    def folders(self) -> list[RunFolder]:
        """Every run folder directly under the outdir (those holding a manifest), by name."""
        if not self.path.is_dir():
            return []
        return [RunFolder(p) for p in sorted(self.path.iterdir())
                if p.is_dir() and p.name != ANALYSIS and (p / files.MANIFEST).exists()]

    # ---- which campaign owns it ----------------------------------------------------------
    def record(self) -> dict | None:
        return read_json(self.path / files.CAMPAIGN)

    def members(self) -> set[str] | None:
        """Folder names of the campaign that owns the outdir now; None when no campaign.json."""
        try:
            record = self.record()
        except DamagedFile:
            return None
        if not record:
            return None
        return set(record.get("runs", [])) | set(record.get("packings", []))

    def claim(self, name: str, source: dict, runs: list[str], packings: list[str], force: bool = False) -> None:
        """Make the outdir campaign ``name``'s; refuse another campaign's outdir unless ``force``.
        An edited campaign of the same name keeps its earlier sources in ``history``."""
        record = self.record() or {}
        if record and record.get("name") != name and not force:
            raise RunFolderError(f"{self.path} belongs to campaign '{record.get('name')}', not '{name}': "
                                 "choose another -o, or pass --force-outdir to add this campaign's runs beside "
                                 "its own (status and analyze then show both campaigns' runs)")
        if record and record.get("name") != name:  # --force-outdir: the other campaign's runs stay members
            runs = sorted(set(record.get("runs", [])) | set(runs))
            packings = sorted(set(record.get("packings", [])) | set(packings))
        history = list(record.get("history", []))
        if record and record.get("source") != source:
            history.append({"name": record.get("name"), "source": record.get("source"),
                            "replaced": time.strftime("%Y-%m-%dT%H:%M:%S")})
        owners = sorted(set(record.get("owners", [record.get("name")] if record else [])) | {name})
        write_json(self.path / files.CAMPAIGN, {"name": name, "source": source, "runs": runs,
                                                "packings": packings, "owners": owners, "history": history})

    @contextmanager
    def lock(self):
        """Hold the outdir's lock for as long as one granwall process works in it."""
        self.check(create=True)
        with files.exclusive(self.path):
            yield self
