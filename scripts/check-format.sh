#!/usr/bin/env bash
# Fails when clang-format would change any C++ file of the project.
set -euo pipefail
cd "$(dirname "$0")/.."
bad=$(git ls-files '*.h' '*.cpp' | xargs clang-format --dry-run -Werror 2>&1 | grep -c "error:" || true)
if [ "$bad" != "0" ]; then
  git ls-files '*.h' '*.cpp' | xargs clang-format --dry-run -Werror 2>&1 | grep "error:" | head -20
  echo "check-format: clang-format would change the files above (run: git ls-files '*.h' '*.cpp' | xargs clang-format -i)"
  exit 1
fi
echo "check-format: ok"
