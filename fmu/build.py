"""Build the FMUs (`TractorSemitrailer.fmu`, `Noop.fmu`) with the system C compiler.

    python -m cosim.fmu.build [--model NAME] [--out DIR]

prints the path of the .fmu as its last line. From Python: `build_fmu()` always builds,
`ensure_fmu()` returns a cached build (``$SLOSH_COSIM_CACHE/fmu`` or ``~/.cache/slosh-cosim/fmu``,
one folder per hash of the sources) and builds only when the sources changed.

The FMU holds `modelDescription.xml` (its `<SourceFiles>` list what to compile),
`binaries/linux64/<model>.so`, `sources/` (all C files and the generated `model_vars.h`), so
another platform can rebuild the binary from the FMU alone (e.g.
`fmpy.build.build_platform_binary`), and `documentation/index.html`.
"""
from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from cosim.fmu.codegen import documentation_html, model_description_xml, model_vars_header, source_files
from cosim.fmu.variables import MODELS

CFLAGS = ["-O2", "-fPIC", "-shared", "-std=c99", "-fvisibility=hidden", "-Wall", "-Wextra"]
LIBS = ["-lm"]
_PKG = Path(__file__).resolve().parent
_README = _PKG / "README.md"


class BuildError(RuntimeError):
    """The C compiler failed or is missing; the message holds its output."""


def _compiler() -> str:
    for name in (os.environ.get("CC", ""), "cc", "gcc"):
        if name and shutil.which(name):
            return name
    raise BuildError("no C compiler found (tried $CC, cc, gcc)")


def _platform_dir() -> str:
    if sys.platform.startswith("linux"):
        return "linux64"
    if sys.platform == "darwin":
        return "darwin64"
    raise BuildError(f"cosim.fmu.build supports Linux and macOS hosts, not {sys.platform}")


def sources_hash(model: str = "TractorSemitrailer") -> str:
    """Hash of everything the FMU is built from (C sources, variable table, generators, flags)."""
    h = hashlib.sha256()
    h.update(model.encode())
    h.update(" ".join(CFLAGS + LIBS).encode())
    for path in [*source_files(model), _PKG / "variables.py", _PKG / "codegen.py", _README, Path(__file__).resolve()]:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def build_fmu(model: str = "TractorSemitrailer", out_dir: Path | None = None) -> Path:
    """Compile `model` and zip it into `<out_dir>/<model>.fmu`; returns that path.

    `out_dir` defaults to the current directory. Raises BuildError when compiling fails.
    """
    if model not in MODELS:
        raise ValueError(f"unknown model {model!r}; known: {sorted(MODELS)}")
    out_dir = Path.cwd() if out_dir is None else Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"fmu-{model}-") as tmp:
        root = Path(tmp) / model
        src = root / "sources"
        binaries = root / "binaries" / _platform_dir()
        src.mkdir(parents=True)
        binaries.mkdir(parents=True)
        for path in source_files(model):
            shutil.copy2(path, src / path.name)
        (src / "model_vars.h").write_text(model_vars_header(model))
        (root / "modelDescription.xml").write_text(model_description_xml(model))
        (root / "documentation").mkdir()
        (root / "documentation" / "index.html").write_text(documentation_html(model, _README.read_text()))
        c_files = [str(src / s) for s in MODELS[model]["sources"]]
        suffix = ".dylib" if sys.platform == "darwin" else ".so"
        cmd = [_compiler(), *CFLAGS, f"-I{src}", "-o", str(binaries / f"{model}{suffix}"), *c_files, *LIBS]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise BuildError(f"compiling {model} failed:\n{' '.join(cmd)}\n{proc.stdout}{proc.stderr}")
        fmu_tmp = Path(tmp) / f"{model}.fmu"
        with zipfile.ZipFile(fmu_tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            for path in sorted(root.rglob("*")):
                if path.is_file():
                    zf.write(path, path.relative_to(root).as_posix())
        target = out_dir / f"{model}.fmu"
        shutil.move(str(fmu_tmp), target)  # atomic within a file system, so readers never see half a file
    return target.resolve()


def cache_dir() -> Path:
    """Root of the FMU cache: ``cosim.common.cache.cache_root() / "fmu"``."""
    from cosim.common.cache import cache_root

    return cache_root() / "fmu"


def ensure_fmu(model: str = "TractorSemitrailer") -> Path:
    """Path of a built `model` FMU, building it (with a note on stderr) if the cache lacks it."""
    target_dir = cache_dir() / sources_hash(model)
    target = target_dir / f"{model}.fmu"
    if target.is_file():
        return target
    print(f"building {model}.fmu (first use) ...", file=sys.stderr)
    return build_fmu(model, target_dir)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cosim.fmu.build", description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="TractorSemitrailer", choices=sorted(MODELS))
    parser.add_argument("--out", type=Path, default=None, help="output directory (default: current directory)")
    args = parser.parse_args(argv)
    try:
        path = build_fmu(args.model, args.out)
    except BuildError as exc:
        print(exc, file=sys.stderr)
        return 1
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
