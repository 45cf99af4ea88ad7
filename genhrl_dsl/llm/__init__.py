"""`genhrlc generate`: language models write `.genhrl`, the checker repairs them.

`providers` (one adapter per official SDK, shared retries), `prompts` (assembled from the
project's sources), `grammar` (the decoding grammar derived from `grammar/genhrl.lark`),
`pipeline` (plan, per-skill stages, repair rounds, best attempt), `records` (the audit trail).
Uses `syntax`, `check`, `diagnostics` and `robots`; never JAX.
"""
