#!/usr/bin/env bash
# The C++ lines changed since .ci/format-base follow .clang-format (scripts/format-check.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
command -v git-clang-format > /dev/null || apt-get install -y -qq clang-format > /dev/null
scripts/format-check.sh
