#!/usr/bin/env bash
# Create .venv/ in the repository root and install the pinned dependencies and the
# packages of src/ (editable). Idempotent: a second run with unchanged requirements does nothing.
# PYTHON=python3.11 scripts/setup.sh picks the interpreter of a new .venv (default python3).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
python="${PYTHON:-python3}"
stamp=".venv/.fara-setup-stamp"
# (the law modules' names too: each is an executable of fara_controller, see its setup.py)
want="$( (cat requirements.txt requirements.lock src/*/setup.py; ls src/fara_controller/fara_controller/laws/) | sha256sum | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
echo "fara: setting up .venv (pinned dependencies, editable packages)..." >&2
[ -x .venv/bin/python ] || "$python" -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -r requirements.txt -c requirements.lock
# setuptools prints an "Editable installation" notice for each package: shown only on failure
log="$(mktemp -t fara-setup.XXXXXX)"
for xml in src/*/package.xml; do  # every package of src/
  if ! .venv/bin/python -m pip install --quiet --no-deps --no-build-isolation \
      -e "$(dirname "$xml")" >"$log" 2>&1; then
    cat "$log" >&2
    rm -f "$log"
    exit 1
  fi
done
rm -f "$log"
# Compile every kernel into the cache now (fara_common.compiled says where), so no node, run or
# test compiles (~20 s of CPU once).
.venv/bin/python -m fara_studies.kernels
echo "$want" > "$stamp"
echo "fara: .venv ready ($(.venv/bin/fara --version 2>/dev/null || echo 'fara CLI installed'))" >&2
