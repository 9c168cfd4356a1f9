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
compile_python() { .venv/bin/python -m compileall -q -x '/tests?/' "$site" src >/dev/null || true; }
jobs=()
trap '[ ${#jobs[@]} -eq 0 ] || kill "${jobs[@]}" 2>/dev/null' EXIT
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
    echo "$sources" > .venv/.numba-sources
fi
# Compile the jitted model, observer, controller, feasibility check, the codecs' frame kernels
# and the bag reader once now (about 45 s of CPU after a change), so that the graph's nodes,
# which all start at once, load them from the cache instead of compiling them together in their
# first step. The cores need nothing of airship_msgs: they compile while it builds.
cores=
if ! ls src/airship_sil/__pycache__/chunks*.nbi >/dev/null 2>&1; then
    echo "compiling the model, codecs and bag reader (numba, once)"
    .venv/bin/python -c "from airship_controller.smc import SlidingModeController, load_controller_config
from airship_estimator.ukf import LumpedUncertaintyObserver, load_observer_config
from airship_model.scenario import load_scenario
from airship_sim.plant import Plant
scenario = load_scenario('paper', duration_s=0.01)
vehicle = scenario.load_vehicle()
Plant.compile(scenario)
LumpedUncertaintyObserver.compile(vehicle, load_observer_config())
SlidingModeController.compile(vehicle, load_controller_config())" > .venv/.compile-cores.log 2>&1 &
    cores=$!
    jobs+=("$cores")
fi
# The ROS 2 interface package (CMake, rosidl) is built from source against the ROS wheels,
# without build isolation so that ament finds the wheels in this environment. Rebuilt only when
# its sources change.
messages=$(find src/airship_msgs -type f \( -name '*.msg' -o -name '*.txt' -o -name '*.xml' -o -name '*.toml' -o -name '*.py' \) -print0 \
           | sort -z | xargs -0 cat | cat - scripts/ros-build-requirements.txt | sha256sum | cut -d' ' -f1)
if [ "$(cat .venv/.airship-msgs-sources 2>/dev/null)" != "$messages" ]; then
    "${pip[@]}" --no-build-isolation ./src/airship_msgs
    echo "$messages" > .venv/.airship-msgs-sources
fi
if [ -n "$cores" ]; then
    wait "$cores" || { cat .venv/.compile-cores.log >&2; echo "setup: compiling the cores failed" >&2; exit 1; }
    .venv/bin/python -c "import tempfile, pathlib
from airship_sil.loop import run_scenario
from airship_sil.bag import read_run, write_run_bag
from airship_sil.metrics import run_metrics
from airship_model.scenario import load_scenario
scenario = load_scenario('paper', duration_s=0.01)
log = run_scenario(scenario, 'usmc')
run_metrics(log, scenario, scenario.load_vehicle())
with tempfile.TemporaryDirectory(prefix='airship-sil-warm-') as scratch:
    read_run(write_run_bag(log, pathlib.Path(scratch) / 'bag', {}), {})"
fi
wait "$byte_compile"
compile_python          # what the interface package added meanwhile
trap - EXIT
