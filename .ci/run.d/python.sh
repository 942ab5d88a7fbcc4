#!/usr/bin/env bash
# CI: the Python client's tests (tests/python, pytest) against the chaindyn-server that step 1
# built in build/; each test session starts its own server on a free port with a temp --data.
# Debian's interpreter explicitly: a python3 earlier on PATH (pyenv, venv) may lack numpy.
set -euo pipefail
cd "$(dirname "$0")/../.."
server=build/server/chaindyn-server
[[ -x "$server" ]] || { echo "python.sh: no $server (CI step 1 builds it)"; exit 1; }
py=/usr/bin/python3
"$py" -c 'import numpy, pytest, jsonschema' || { echo "python.sh: needs python3-numpy, python3-pytest and python3-jsonschema (scripts/install-deps.sh)"; exit 1; }
CHAINDYN_BUILD_DIR="$PWD/build" timeout 300 "$py" -m pytest -q -p no:cacheprovider tests/python
