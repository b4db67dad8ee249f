"""RunFolder: the one object that knows a run folder's files, manifest, parameters and states."""

from __future__ import annotations

import time
from contextlib import contextmanager
from pathlib import Path

from pydantic import ValidationError

from granwall.model.schema import Scene
from granwall.runfolder import files
from granwall.runfolder.files import DamagedFile, RunFolderError, read_json, write_json
from granwall.runfolder.identity import Identity
from granwall.runfolder.integrity import alive, input_problem, record, sha256
from granwall.runfolder.manifest import Manifest

#: States beyond the manifest's status that a reader may see.
DERIVED_STATES = ("interrupted", "stale", "damaged", "missing")


class RunFolder:
    """The folder of one run (one state point): ``RunFolder(path)``; nothing is read until asked."""

    def __init__(self, path: Path | str):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    @property
    def name(self) -> str:
        return self.path.name

    def file(self, name: str) -> Path:
        return self.path / name

    def exists(self) -> bool:
        return self.file(files.MANIFEST).exists()

    # ---- manifest and parameters ------------------------------------------------------
    def manifest(self) -> Manifest:
        """The manifest, validated; RunFolderError when there is none, DamagedFile when it is bad."""
        path = self.file(files.MANIFEST)
        data = read_json(path)
        if data is None:
            raise RunFolderError(f"{self.path}: not a run folder (no {files.MANIFEST})")
        try:
            return Manifest.model_validate(data)
        except ValidationError as err:
            first = err.errors()[0]
            where = ".".join(map(str, first["loc"])) or "manifest"
            raise DamagedFile(path, f"{where}: {first['msg']} ({err.error_count()} problem(s))") from None

    def write(self, manifest: Manifest) -> Manifest:
        write_json(self.file(files.MANIFEST), manifest.model_dump(mode="json"))
        return manifest

    def update(self, **changes) -> Manifest:
        """Read, change, validate and write the manifest; return it."""
        data = self.manifest().model_dump(mode="json") | changes
        try:
            manifest = Manifest.model_validate(data)
        except ValidationError as err:
            raise RunFolderError(f"{self.path}: bad manifest update: {err.errors()[0]}") from None
        return self.write(manifest)

    def params(self, manifest: Manifest | None = None) -> Scene:
        """The run's resolved parameters, validated; DamagedFile when params.json or the deck
        differ from what the manifest recorded when the folder was written."""
        self.check_inputs(manifest)
        path = self.file(files.PARAMS)
        data = read_json(path)
        if data is None:
            raise DamagedFile(path, "missing")
        try:
            return Scene.model_validate(data)
        except ValidationError as err:
            raise DamagedFile(path, f"not a valid scene: {err.errors()[0]['msg']}") from None

    def raw_params(self) -> dict:
        return read_json(self.file(files.PARAMS)) or {}

    def check_inputs(self, manifest: Manifest | None = None) -> None:
        """DamagedFile naming the first input (params.json, the deck) that changed since the
        manifest recorded it ("params.json changed since the run: mu_wall 0.5 -> 0.25")."""
        m = manifest or self.manifest()
        problem = input_problem(self.path, m)
        if problem:
            raise DamagedFile(*problem)

    def record_inputs(self, manifest: Manifest) -> Manifest:
        """``manifest`` with params.json and its deck recorded as they are now."""
        inputs = {n: record(self.file(n)) for n in (files.PARAMS, manifest.deck) if self.file(n).exists()}
        return Manifest.model_validate(manifest.model_dump(mode="json") | {"inputs": inputs,
                                                                          "recorded_params": self.raw_params()})

    @classmethod
    def create(cls, path: Path, scene: Scene, deck_name: str, deck_text: str, manifest: Manifest) -> "RunFolder":
        """Write a new run folder: its deck, params.json and a pending manifest."""
        folder = cls(path)
        folder.path.mkdir(parents=True, exist_ok=True)
        folder.file(deck_name).write_text(deck_text)
        write_json(folder.file(files.PARAMS), scene.model_dump(mode="json"))
        folder.write(folder.record_inputs(manifest))
        return folder

    # ---- states -------------------------------------------------------------------------
    def state(self, current: Identity | None = None) -> str:
        """pending | running | done | failed | interrupted (its process is gone) | stale (done,
        but ``current`` identity differs) | missing | 'damaged: <file>: <reason>'."""
        try:
            m = self.manifest()
        except DamagedFile as exc:
            return str(exc)
        except RunFolderError:
            return "missing"
        if m.status == "running" and not m.stopped and (m.batch_job or alive(m.pid, m.pid_start)):
            return "running"
        problem = input_problem(self.path, m)
        if problem:
            return str(DamagedFile(*problem))
        if m.status == "running":
            return "interrupted"
        if current is not None and m.status in ("done", "failed") and self.stale_parts(m, current):
            return "stale"
        return m.status

    @staticmethod
    def stale_parts(manifest: Manifest, current: Identity) -> list[str]:
        """Identity parts that changed since the run; none when the user accepted ``current``."""
        return [] if manifest.accepted_identity == current.key else manifest.identity.differences(current)

    # ---- lock ---------------------------------------------------------------------------
    @contextmanager
    def lock(self):
        """Hold this folder's exclusive lock (granwall run, exec and batch jobs all take it)."""
        self.path.mkdir(parents=True, exist_ok=True)
        with files.exclusive(self.path):
            yield self

    # ---- logs, checkpoints, outputs ------------------------------------------------------
    @property
    def log(self) -> Path:
        return self.file(files.LOG)

    def earlier_logs(self) -> list[Path]:
        """Logs of earlier tries (interrupted, or failed: LAMMPS killed, crashed), oldest first."""
        return sorted(p for tag in files.KEPT_LOG_TAGS for p in self.path.glob(files.kept_log("*", tag)))

    def logs(self) -> list[Path]:
        """Every log of the run that counts: interrupted tries, oldest first, then the current one."""
        return [*self.earlier_logs(), *([self.log] if self.log.exists() else [])]

    def warning_lines(self) -> list[str]:
        """Every WARNING line of the run's logs (every try), trailing blanks cut as the manifest
        holds them; what `granwall status` and the report count."""
        lines = []
        for log in self.logs():
            try:
                text = log.read_text(errors="replace")
            except OSError:
                continue
            lines += [line.rstrip() for line in text.splitlines() if line.startswith("WARNING")]
        return lines

    def keep_log(self, tag: str) -> Path | None:
        """Move the current log aside as ``log.<time>.<tag>`` (interrupted, failed); never delete it."""
        if not self.log.exists():
            return None
        target = self.file(files.kept_log(time.time_ns(), tag))
        self.log.rename(target)
        return target

    def checkpoints(self) -> list[Path]:
        """Existing checkpoint files, newest first."""
        found = [p for p in (self.file(c) for c in files.CHECKPOINTS) if p.exists()]
        return sorted(found, key=lambda p: p.stat().st_mtime, reverse=True)

    def set_aside(self, everything: bool = False) -> Path | None:
        """Move the outputs of an earlier try into previous-<time>/ (nothing is deleted);
        ``everything``: its manifest and decks too (a stale run made anew)."""
        keep = {files.PARAMS, files.LOCK, files.JOB} if everything else files.OWN_FILES | {files.JOB}
        stale = [p for p in self.path.iterdir() if p.name not in keep and not p.name.startswith((files.JOB_PREFIX, files.PREVIOUS))
                 and p.suffix not in (".out", ".err")]
        if not stale:
            return None
        target = self.file(f"{files.PREVIOUS}{time.strftime('%Y%m%dT%H%M%S')}-{time.time_ns() % 10**6:06d}")
        target.mkdir()
        for p in stale:
            p.rename(target / p.name)
        return target

    def record_outputs(self) -> dict:
        """Size and SHA-256 of every file the run wrote (what readers check later)."""
        skip = files.OWN_FILES | {files.JOB, files.RESUME_DECK}
        out = {}
        for p in sorted(self.path.iterdir()):
            if p.is_file() and p.name not in skip and not p.name.startswith("."):
                out[p.name] = {"bytes": p.stat().st_size, "sha256": sha256(p)}
        return out

    def output(self, name: str, manifest: Manifest | None = None) -> Path:
        """The path of output ``name``, checked against what the manifest says was written;
        DamagedFile when it is missing, shorter, longer or changed."""
        path = self.file(name)
        record = (manifest or self.manifest()).outputs.get(name)
        if not path.exists():
            raise DamagedFile(path, "missing" + (" (the run wrote it)" if record else ""))
        if record is None:
            return path  # written before outputs were recorded, or not a recorded output
        size = path.stat().st_size
        if size != record.bytes:
            raise DamagedFile(path, f"{size} bytes, the run wrote {record.bytes}")
        if sha256(path) != record.sha256:
            raise DamagedFile(path, "contents changed since the run wrote it (SHA-256 differs)")
        return path


