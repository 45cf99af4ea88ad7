"""Training checkpoints and final policies on disk, with orbax, safe against a kill at any moment.

    checkpoints/<step>/       one orbax checkpoint: {"train": train state, "bank": StateBank}
    policy/ + policy.json     a trained skill's final parameters and its PolicySpec

A checkpoint is written by orbax's synchronous `Checkpointer`, pinned to its atomic-rename
layout: orbax writes everything into `<step>.orbax-checkpoint-tmp`, writes its marker
`commit_success.txt` there last, and only then renames the folder to `<step>`. So when
`save_checkpoint` returns the checkpoint is complete, and a process killed mid-write leaves
only the temporary folder (orbax does not fsync: a kill is covered, a power cut is not). `latest_checkpoint` takes the newest folder whose name is a step
number and which holds orbax's marker, so neither a temporary folder nor anything else in the
folder is ever picked. The state bank is saved inside the checkpoint, so a resumed run gets the
bank of exactly the step it resumes from.

Pruning keeps the newest `keep` checkpoints, and saving a step that exists replaces it. A
checkpoint is removed by renaming it to a temporary name first, so a kill during the removal
cannot leave a half-deleted `<step>`; only finished step folders and the temporary folders of
steps are ever removed, never other files.

A final policy is complete when `policy.json` exists: it is written (atomically) after the
parameters, and removed before they are overwritten.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path
from typing import Any

import jax
import orbax.checkpoint as ocp

from genhrl_dsl.atomic import write_atomic
from genhrl_dsl.env.banks import StateBank

KEEP_CHECKPOINTS = 3
POLICY_SPEC_FILE = "policy.json"
POLICY_PARAMS_DIR = "policy"

TMP_SUFFIX = ocp.path.atomicity.TMP_DIR_SUFFIX
COMMIT_MARKER = ocp.path.atomicity.COMMIT_SUCCESS_FILE
STEP_NAME = r"\d+"


def _checkpointer() -> ocp.Checkpointer:
    """Synchronous, so a returned save is a finished one; atomic rename, so an unfinished one
    never carries the final name."""
    return ocp.Checkpointer(
        ocp.StandardCheckpointHandler(), temporary_path_class=ocp.path.atomicity.AtomicRenameTemporaryPath,
    )


def _abstract(tree):
    """Restore targets: shape, dtype and sharding of every leaf of `tree`."""
    return jax.tree.map(ocp.utils.to_shape_dtype_struct, tree)


def _is_finished(path: Path) -> bool:
    return path.is_dir() and not path.is_symlink() and (path / COMMIT_MARKER).is_file()


def checkpoint_steps(directory: Path) -> list[int]:
    """The steps of the finished checkpoints in `directory`, oldest first."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    return sorted(
        int(entry.name) for entry in directory.iterdir() if re.fullmatch(STEP_NAME, entry.name) and _is_finished(entry)
    )


def latest_checkpoint(directory: Path) -> int | None:
    """The newest finished checkpoint's step, None when there is none."""
    steps = checkpoint_steps(directory)
    return steps[-1] if steps else None


def save_checkpoint(directory: Path, step: int, tree: Any, bank: StateBank, *, keep: int = KEEP_CHECKPOINTS) -> Path:
    """Write checkpoint `step` of a train state (any pytree of arrays) and its bank, then keep
    only the newest `keep` checkpoints. Returns the checkpoint's folder once it is complete."""
    if step < 0:
        raise ValueError(f"a checkpoint step is a non-negative integer, not {step}")
    if keep < 1:
        raise ValueError("keep at least one checkpoint")
    directory = Path(directory).absolute()  # newer orbax refuses relative paths
    directory.mkdir(parents=True, exist_ok=True)
    _remove_leftovers(directory, STEP_NAME)
    final = directory / str(step)
    if final.exists():
        _remove(final)
    _checkpointer().save(final, {"train": tree, "bank": bank})
    for old in checkpoint_steps(directory)[:-keep]:
        _remove(directory / str(old))
    return final


def restore_checkpoint(directory: Path, step: int, like_tree: Any) -> tuple[Any, StateBank]:
    """Checkpoint `step`'s train state, shaped, typed and placed like `like_tree`, and its bank."""
    path = Path(directory).absolute() / str(step)
    if not _is_finished(path):
        raise FileNotFoundError(f"{path} is not a finished checkpoint")
    checkpointer = _checkpointer()
    stored = checkpointer.metadata(path).item_metadata.tree["bank"]
    capacity, nq = stored["qpos"].shape
    like_bank = StateBank.empty(capacity, nq, stored["qvel"].shape[1])
    restored = checkpointer.restore(path, _abstract({"train": like_tree, "bank": like_bank}))
    return restored["train"], restored["bank"]


def has_policy(directory: Path) -> bool:
    """Whether `directory` holds a final policy (its `policy.json` is written last)."""
    return (Path(directory) / POLICY_SPEC_FILE).is_file()


def save_policy(directory: Path, spec_json: str, params_tree: Any, *, force: bool = False) -> None:
    """Write a final policy: parameters to `policy/`, then its spec to `policy.json`. An existing
    final policy is replaced only with `force`."""
    directory = Path(directory).absolute()
    if has_policy(directory) and not force:
        raise FileExistsError(f"{directory / POLICY_SPEC_FILE} exists; pass force=True to replace the policy")
    directory.mkdir(parents=True, exist_ok=True)
    (directory / POLICY_SPEC_FILE).unlink(missing_ok=True)
    _remove_leftovers(directory, re.escape(POLICY_PARAMS_DIR))
    params = directory / POLICY_PARAMS_DIR
    if params.exists():
        _remove(params)
    _checkpointer().save(params, params_tree)
    write_atomic(directory / POLICY_SPEC_FILE, spec_json)


def read_policy_spec(directory: Path) -> str:
    """The final policy's spec JSON (to build the `like_tree` that `load_policy` needs)."""
    path = Path(directory) / POLICY_SPEC_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{directory} holds no final policy ({POLICY_SPEC_FILE} is missing)")
    return path.read_text(encoding="utf-8")


def load_policy(directory: Path, like_tree: Any) -> Any:
    """The final policy's parameters, shaped, typed and placed like `like_tree`."""
    read_policy_spec(directory)
    return _checkpointer().restore(Path(directory).absolute() / POLICY_PARAMS_DIR, _abstract(like_tree))


def _remove(path: Path) -> None:
    """Delete a finished orbax folder without ever leaving a partial one under its own name;
    anything else of that name is the user's and is left alone."""
    if not _is_finished(path):
        raise FileExistsError(f"{path} exists and is not an orbax checkpoint; move it away")
    doomed = path.with_name(f"{path.name}{TMP_SUFFIX}-removed")
    if doomed.exists():
        shutil.rmtree(doomed)
    path.rename(doomed)
    shutil.rmtree(doomed)


def _remove_leftovers(directory: Path, name: str) -> None:
    """Delete the temporary folders a killed save or removal of `name` (a regex) left behind:
    `<name>.orbax-checkpoint-tmp*`."""
    leftover = re.compile(rf"{name}{re.escape(TMP_SUFFIX)}.*")
    for entry in directory.iterdir():
        if leftover.fullmatch(entry.name) and entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
