#!/usr/bin/env bash
# Sets up everything the test suite needs on a fresh Debian/Ubuntu machine, then runs
# every test (solver, dashboard state, browser, screenshots, deployment).
#   * Debian packages: chromium (browser tests), fonts-liberation (the page's Arial: the
#     screenshot references were drawn with it, and chromium only recommends it, so a machine
#     without it renders wider DejaVu text and every screenshot differs), nginx, openssl and
#     libjemalloc2 (deployment tests: deploy/serve.sh serves with jemalloc, as the image does)
#   * a virtual environment .venv with the project and its [app,test] extras,
#     constrained to the versions locked in deploy/requirements-lock.txt
# Extra arguments go to pytest, e.g.  bash scripts/run-tests.sh tests/vis_core -q
set -euo pipefail
cd "$(dirname "$0")/.."

sudo_cmd=""
if [ "$(id -u)" -ne 0 ]; then sudo_cmd="sudo"; fi
missing=()
[ -x /usr/bin/chromium ] || missing+=(chromium)
[ -f /usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf ] || missing+=(fonts-liberation)
[ -x /usr/sbin/nginx ] || missing+=(nginx)
ls /usr/lib/*-linux-gnu/libjemalloc.so.2 >/dev/null 2>&1 || missing+=(libjemalloc2)
command -v openssl >/dev/null 2>&1 || missing+=(openssl)
if [ ${#missing[@]} -gt 0 ]; then
  echo "run-tests: installing Debian packages: ${missing[*]}"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

python_bin="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  "$python_bin" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
# -c: the dashboard's packages at the versions locked for the Docker image
# (deploy/requirements-lock.txt), so tests run what the lab server runs.
.venv/bin/python -m pip install -q -c deploy/requirements-lock.txt -e ".[app,test]"

export STM_VIS_CHROMIUM="${STM_VIS_CHROMIUM:-/usr/bin/chromium}"
exec .venv/bin/python -m pytest "$@"
