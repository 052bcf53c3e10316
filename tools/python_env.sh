#!/usr/bin/env bash
# The Python interpreter of the tools and tests: a venv at target/pyenv with the pinned packages of
# tools/requirements.txt. Reuses the venv when every pin is already installed (no network then),
# otherwise creates or repairs it with pip.
#
#   PY=$(tools/python_env.sh)        # prints the interpreter path on stdout (pip talks on stderr)
#   source tools/python_env.sh       # also exports RAILVIB_PYTHON=<interpreter path>
#
# The base interpreter is $RAILVIB_BASE_PYTHON, else the first of python3, python3.13,
# python3.12, python3.11 that is Python >= 3.11 (tools/external_vehicle.py needs tomllib).
# Set RAILVIB_PYENV to use another venv directory.

_railvib_python_env() {
    local root venv req py base cand
    root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)" || return 1
    venv="${RAILVIB_PYENV:-$root/target/pyenv}"
    req="$root/tools/requirements.txt"
    py="$venv/bin/python"

    # True when $py runs, is >= 3.11 and has every `name==version` pin of requirements.txt.
    _railvib_pins_ok() {
        [ -x "$py" ] || return 1
        "$py" - "$req" <<'PYEOF' >/dev/null 2>&1
import sys
from importlib import metadata
if sys.version_info < (3, 11):
    sys.exit(1)
for line in open(sys.argv[1], encoding="utf-8"):
    line = line.split("#", 1)[0].strip()
    if not line:
        continue
    name, sep, version = line.partition("==")
    if not sep:
        sys.exit(1)  # only exact pins can be checked offline
    try:
        if metadata.version(name.strip()) != version.strip():
            sys.exit(1)
    except metadata.PackageNotFoundError:
        sys.exit(1)
PYEOF
    }

    if ! _railvib_pins_ok; then
        base="${RAILVIB_BASE_PYTHON:-}"
        if [ -z "$base" ]; then
            for cand in python3 python3.13 python3.12 python3.11; do
                if command -v "$cand" >/dev/null 2>&1 &&
                    "$cand" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
                    base="$cand"
                    break
                fi
            done
        fi
        if [ -z "$base" ]; then
            echo "tools/python_env.sh: need Python >= 3.11 (python3 with venv and pip); set RAILVIB_BASE_PYTHON" >&2
            return 1
        fi
        if ! "$base" -c 'import sys; sys.exit(sys.version_info < (3, 11))' >/dev/null 2>&1; then
            echo "tools/python_env.sh: $base is not a Python >= 3.11" >&2
            return 1
        fi
        # A venv whose interpreter is gone or too old is rebuilt from scratch.
        if [ -e "$venv" ] && ! "$py" -c 'import sys; sys.exit(sys.version_info < (3, 11))' >/dev/null 2>&1; then
            echo "tools/python_env.sh: rebuilding the broken venv $venv" >&2
            rm -rf "$venv"
        fi
        if [ ! -x "$py" ]; then
            echo "tools/python_env.sh: creating $venv with $("$base" --version 2>&1)" >&2
            "$base" -m venv "$venv" >&2 || {
                echo "tools/python_env.sh: '$base -m venv' failed (on Debian: apt-get install python3-venv)" >&2
                return 1
            }
        fi
        echo "tools/python_env.sh: installing tools/requirements.txt into $venv" >&2
        "$py" -m pip install --disable-pip-version-check -q -r "$req" >&2 || {
            echo "tools/python_env.sh: pip install -r tools/requirements.txt failed" >&2
            return 1
        }
        if ! _railvib_pins_ok; then
            echo "tools/python_env.sh: $venv still lacks a pin of tools/requirements.txt" >&2
            return 1
        fi
    fi
    RAILVIB_PYTHON="$py"
    export RAILVIB_PYTHON
    echo "$py"
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
    set -euo pipefail
    _railvib_python_env
else
    # Sourced: export RAILVIB_PYTHON into the caller's shell; returns non-zero on failure.
    _railvib_python_env >/dev/null
    _railvib_status=$?
    unset -f _railvib_python_env _railvib_pins_ok
    return $_railvib_status
fi
