# Lets other repositories lint and format-check their .genhrl specs with pre-commit.
- id: genhrl-lint
  name: genhrlc lint
  description: Check .genhrl skill specs (names, units, hierarchy, rewards, scene) and style lints.
  entry: genhrlc lint
  language: python
  files: \.genhrl$
- id: genhrl-fmt
  name: genhrlc fmt --check
  description: Fail when a .genhrl spec is not in canonical format.
  entry: genhrlc fmt --check
  language: python
  files: \.genhrl$
