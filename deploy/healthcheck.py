"""Docker HEALTHCHECK: exit 0 when the dashboard's liveness endpoint answers 200.

The slim image has no curl, so the check is this standard-library script. It asks the same
port and prefix that deploy/serve.sh serves on (STM_VIS_PORT, STM_VIS_PREFIX). Plain
``/liveness`` answers from Tornado's event loop, so it fails when a callback blocks the loop
for longer than the timeout; ``/liveness?endpoint=/app`` would build a whole session per check
and is left for manual diagnosis.
"""

import os
import sys
import urllib.request


def liveness_url() -> str:
    port = os.environ.get("STM_VIS_PORT", "5006")
    prefix = os.environ.get("STM_VIS_PREFIX", "").strip("/")
    path = f"/{prefix}/liveness" if prefix else "/liveness"
    return f"http://127.0.0.1:{port}{path}"


def main() -> int:
    timeout = float(os.environ.get("STM_VIS_HEALTHCHECK_TIMEOUT_S", "4"))
    try:
        with urllib.request.urlopen(liveness_url(), timeout=timeout) as response:
            return 0 if response.status == 200 else 1
    except OSError as error:  # URLError, connection refused, timeout
        print(f"liveness check failed: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
