# openapi-python-client settings for src/nullspace/generated (see generate.sh). The post hooks are
# the generator's own for `--meta none`, with `--isolated` so that no ruff configuration found
# around the output changes what is generated.
post_hooks:
  - "ruff check . --fix-only --extend-select=I --isolated --no-cache"
  - "ruff format . --isolated --no-cache"
