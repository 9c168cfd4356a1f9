#!/usr/bin/env bash
# Create the virtual environment .venv in the repository root and install the project into it
# (editable, with the test extras). Idempotent: a second run only checks what is installed.
set -euo pipefail
cd "$(dirname "$0")/.."
# One setup of this checkout at a time (the quick start's two commands may be started together):
# a second one waits for the first, then finds everything in place.
exec 9> .venv.lock
if command -v flock >/dev/null && ! flock -n 9; then
    echo "setup: another setup of this checkout is running; waiting for it" >&2
    flock 9
fi
python=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    if ! command -v "$python" >/dev/null; then
        echo "setup: no $python here; CPython 3.10-3.13 is required (set PYTHON=...)" >&2
        exit 1
    fi
    "$python" - <<'PY' || exit 1
import platform, sys
if not (3, 10) <= sys.version_info[:2] <= (3, 13):
    sys.exit('setup: %s is Python %s; CPython 3.10-3.13 is required (set PYTHON=...)'
             % (sys.executable, platform.python_version()))
PY
    "$python" -m venv .venv
    .venv/bin/python -m pip install --quiet --upgrade pip
fi
pip=(.venv/bin/python -m pip install --quiet --disable-pip-version-check --no-compile)
site=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_path("purelib"))')
# Byte-compile what pip installed (not the packages' test suites, which nobody imports) and our
# sources, beside the other steps rather than file by file inside pip: a graph starts ten
# interpreters at once, and they may not write .pyc files themselves (PYTHONDONTWRITEBYTECODE).
# Like pip's own byte-compiling, a module that does not compile (some packages ship files for
# other Python versions) is left to fail where it is imported, not here.
compile_python() { nice -n 10 .venv/bin/python -m compileall -q -x '/tests?/' "$site" src >/dev/null || true; }
jobs=()
trap '[ ${#jobs[@]} -eq 0 ] || kill "${jobs[@]}" 2>/dev/null || true' EXIT
trap 'echo "setup: interrupted; run it again to finish (it keeps what is done)" >&2; exit 130' INT TERM
# The project (editable, with the test extras) and what pip needs to build the ROS 2 interface
# package, in one resolve.
"${pip[@]}" -r scripts/ros-build-requirements.txt -e '.[test]'
compile_python &
byte_compile=$!
jobs+=("$byte_compile")
# numba's on-disk cache checks only a function's own file, not the jitted functions it calls:
# drop every cache when any source changed, so no stale inlined model survives an update.
sources=$(find src -name '*.py' -print0 | sort -z | xargs -0 cat | sha256sum | cut -d' ' -f1)
if [ "$(cat .venv/.numba-sources 2>/dev/null)" != "$sources" ]; then
    find src -name '*.nbi' -delete -o -name '*.nbc' -delete
    rm -f .venv/.kernels-compiled
    echo "$sources" > .venv/.numba-sources
fi
# Compile the jitted model, observer, controller and feasibility check, the codecs' frame
# kernels, the bag writer and reader once now (about 90 s of CPU after a change), so that the
# graph's nodes, which all start at once, load them from the cache instead of compiling them
# together in their first step (scripts/compile_kernels.py). The cores need nothing of
# airship_msgs: they compile while it builds, and the codecs and bags beside them after it.
# The cores' compile is the longest of these, and the others yield it its core (nice). Two
# alternating pairs of fresh-clone setups on 2026-12-24: 223 / 206 s when the codecs and bags
# compiled after the cores, 186 / 186 s so (the same CPU time, no core idle).
compile=(.venv/bin/python scripts/compile_kernels.py)
cores=
if [ ! -e .venv/.kernels-compiled ]; then
    echo "compiling the model, codecs and bag reader (numba, once)"
    "${compile[@]}" cores > .venv/.compile-cores.log 2>&1 &
    cores=$!
    jobs+=("$cores")
fi
# The ROS 2 interface package (CMake, rosidl) is built from source against the ROS wheels,
# without build isolation so that ament finds the wheels in this environment. Rebuilt only when
# its sources change (its kernels' caches go with the old files).
messages=$(find src/airship_msgs -type f \( -name '*.msg' -o -name '*.txt' -o -name '*.xml' -o -name '*.toml' -o -name '*.py' \) -print0 \
           | sort -z | xargs -0 cat | cat - scripts/ros-build-requirements.txt | sha256sum | cut -d' ' -f1)
rebuilt=
if [ "$(cat .venv/.airship-msgs-sources 2>/dev/null)" != "$messages" ]; then
    nice -n 10 "${pip[@]}" --no-build-isolation ./src/airship_msgs
    echo "$messages" > .venv/.airship-msgs-sources
    rebuilt=1
fi
if [ -n "$cores$rebuilt" ]; then
    nice -n 10 "${compile[@]}" io || { echo "setup: compiling the codecs and bag kernels failed" >&2; exit 1; }
fi
if [ -n "$cores" ]; then
    wait "$cores" || { cat .venv/.compile-cores.log >&2; echo "setup: compiling the cores failed" >&2; exit 1; }
    "${compile[@]}" loop || { echo "setup: the first short run failed" >&2; exit 1; }
    touch .venv/.kernels-compiled
fi
wait "$byte_compile"
compile_python          # what the interface package added meanwhile
trap - EXIT INT TERM
