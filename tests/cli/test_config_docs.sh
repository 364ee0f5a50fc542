#!/usr/bin/env bash
# docs/config.md must hold the table that `metarl config --markdown` prints from the schema.
set -euo pipefail
bin=$1
src=$2
"$bin" config --markdown >/tmp/metarl_config_table.$$
if ! python3 - /tmp/metarl_config_table.$$ "$src/docs/config.md" <<'PY'
import sys
table = open(sys.argv[1]).read().strip()
doc = open(sys.argv[2]).read()
sys.exit(0 if table in doc else 1)
PY
then
  echo "docs/config.md is out of date: regenerate its table with 'metarl config --markdown'"
  rm -f /tmp/metarl_config_table.$$
  exit 1
fi
rm -f /tmp/metarl_config_table.$$
echo "docs/config.md matches the schema"
