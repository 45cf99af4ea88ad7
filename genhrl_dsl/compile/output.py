"""What `genhrlc compile SPEC -o DIR` writes: `scene.xml`, `ir.json` and `manifest.json`.

`scene.xml` is the compiled scene's own MJCF: visual meshes are stripped before it is written,
so it names no mesh, texture or include file and loads with `mujoco.MjModel.from_xml_path` from
any folder, with every object named as in the spec. `ir.json` is the checked program the build
came from, `manifest.json` the observation layout and term lists (`genhrl_dsl.compile.manifest`).
Every file is written atomically.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from genhrl_dsl.atomic import write_atomic
from genhrl_dsl.check import ir
from genhrl_dsl.compile.manifest import make_manifest
from genhrl_dsl.compile.scene import CompiledScene, build_model
from genhrl_dsl.diagnostics import Diagnostic

SCENE_FILE = "scene.xml"
IR_FILE = "ir.json"
MANIFEST_FILE = "manifest.json"


@dataclass(frozen=True)
class CompileResult:
    out_dir: Path | None
    """The folder written to; None when a diagnostic stopped the build."""
    diagnostics: tuple[Diagnostic, ...]

    @property
    def ok(self) -> bool:
        return self.out_dir is not None


def write_build(program: ir.Program, compiled: CompiledScene, out_dir: Path) -> Path:
    """Write the three build files into `out_dir` (created if needed) and return it."""
    out_dir = Path(out_dir)
    write_atomic(out_dir / SCENE_FILE, compiled.xml)
    write_atomic(out_dir / IR_FILE, program.model_dump_json(indent=2))
    write_atomic(out_dir / MANIFEST_FILE, make_manifest(program, compiled.tables).model_dump_json(indent=2))
    return out_dir


def compile_program(program: ir.Program, out_dir: Path, *, spec_dir: Path | None = None) -> CompileResult:
    """Build the scene of a checked program and write its build files; diagnostics instead of
    files when the spec cannot be realised."""
    build = build_model(program, spec_dir=spec_dir)
    if build.scene is None:
        return CompileResult(out_dir=None, diagnostics=build.diagnostics)
    return CompileResult(out_dir=write_build(program, build.scene, out_dir), diagnostics=build.diagnostics)
