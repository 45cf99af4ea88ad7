"""The back end: a checked IR program becomes a MuJoCo scene and pure JAX functions.

`build_model` compiles the robot and the task's objects into one MuJoCo model with lookup
tables; `make_manifest` describes each skill's observation layout, terms and action;
`compile_program` writes `scene.xml`, `ir.json` and `manifest.json` for `genhrlc compile`.
Importing this package imports neither MuJoCo nor JAX; building a scene does.
"""

from genhrl_dsl.compile.lookup import SceneTables
from genhrl_dsl.compile.manifest import Manifest, make_manifest
from genhrl_dsl.compile.output import CompileResult, compile_program, write_build
from genhrl_dsl.compile.scene import CompiledScene, SceneBuild, build_model

__all__ = [
    "CompileResult",
    "CompiledScene",
    "Manifest",
    "SceneBuild",
    "SceneTables",
    "build_model",
    "compile_program",
    "make_manifest",
    "write_build",
]
