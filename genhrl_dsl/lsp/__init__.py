"""The `.genhrl` language server (`genhrlc lsp`), built on pygls and the project's own parser,
checker and formatter: diagnostics while typing, hover, completion, go to definition, references,
document symbols, formatting and quick fixes.

Like the checker it never imports JAX, and on a warm robot-table cache not even `mujoco`.
Importing this package imports nothing else; `genhrl_dsl.lsp.server.serve` runs the server.
"""
