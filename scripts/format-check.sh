#!/usr/bin/env bash
# Checks that the C++ lines changed since a base commit follow .clang-format
# (git clang-format formats only the changed lines; the rest of the tree keeps its layout).
#   scripts/format-check.sh          base: the commit named in .ci/format-base
#   scripts/format-check.sh REV      base: REV
#   scripts/format-check.sh --fix    rewrite the changed lines in the work tree instead
# Exits 1 and prints the diff when a changed line is not formatted.
set -euo pipefail
cd "$(dirname "$0")/.."
fix=0
if [[ "${1:-}" == "--fix" ]]; then fix=1; shift; fi
base=${1:-$(tr -d '[:space:]' < .ci/format-base)}
command -v git-clang-format > /dev/null || { echo "format-check: git-clang-format not found (Debian: clang-format)"; exit 1; }
if ! git cat-file -e "$base^{commit}" 2> /dev/null; then
  echo "format-check: base $base is not in this clone (shallow?); checking the last commit only"
  base=HEAD~1
fi
exts=cpp,hpp,cc,h
if (( fix )); then
  git clang-format --quiet --extensions "$exts" "$base" || true
  exit 0
fi
out=$(git clang-format --diff --extensions "$exts" "$base" -- . 2>&1 || true)
if [[ -z "$out" || "$out" == *"no modified files to format"* || "$out" == *"did not modify any files"* ]]; then
  echo "format-check: the C++ lines changed since ${base:0:12} follow .clang-format"
  exit 0
fi
echo "$out"
echo "format-check: the lines above differ from .clang-format (scripts/format-check.sh --fix rewrites them)"
exit 1
