#!/bin/sh
# Start the stm-vis dashboard: `panel serve app` configured from environment variables.
#
# The Docker image's ENTRYPOINT and a lab machine's systemd unit both run this script, so the
# container and a bare-metal install serve with the same options. Run it from the directory
# that holds app/ (the image's WORKDIR, or the repository root). Extra arguments are passed on
# to `panel serve` unchanged (e.g. --oauth-provider ...). deploy/README.md explains each option.
#
#   STM_VIS_APP                        app directory to serve              [app]
#   STM_VIS_ADDRESS                    address to listen on                [0.0.0.0]
#   STM_VIS_PORT                       port to listen on                   [5006]
#   STM_VIS_ALLOWED_ORIGINS            websocket origins, comma separated  [localhost:$PORT]
#                                      (host[:port] the browser shows; never '*')
#   STM_VIS_PREFIX                     URL prefix, e.g. stm-vis            [none]
#   STM_VIS_NUM_PROCS                  worker processes (0 = one per core) [1]
#   STM_VIS_NUM_THREADS                thread pool for callbacks           [none]
#   STM_VIS_USE_XHEADERS               1 behind a TLS proxy (nginx)        [0]
#   STM_VIS_BASIC_AUTH                 credentials file, JSON {"user": "pw"} [none]
#   STM_VIS_COOKIE_SECRET              required with basic auth / OAuth    [none]
#   STM_VIS_ADMIN                      1 adds the /admin page              [0]
#   STM_VIS_CHECK_UNUSED_SESSIONS_MS   how often to look for unused ones   [10000]
#   STM_VIS_UNUSED_SESSION_LIFETIME_MS drop a session this long unused     [60000]
#   STM_VIS_WEBSOCKET_MAX_MESSAGE_BYTES largest websocket message          [20971520]
#   STM_VIS_LOG_LEVEL                  panel/bokeh log level               [info]
#   STM_VIS_ALLOCATOR                  malloc for the server: auto, pymalloc, [auto]
#                                      or a path to a malloc library to preload
#                                      (auto: Debian's libjemalloc2 when installed)
#   STM_VIS_DRY_RUN                    1 prints the command instead        [0]
set -eu

port="${STM_VIS_PORT:-5006}"
origins="${STM_VIS_ALLOWED_ORIGINS:-localhost:${port}}"

case "$origins" in
    *'*'*) echo "serve.sh: STM_VIS_ALLOWED_ORIGINS must list hosts, not '*'" >&2; exit 2 ;;
esac

set -- \
    --address "${STM_VIS_ADDRESS:-0.0.0.0}" \
    --port "$port" \
    --liveness \
    --num-procs "${STM_VIS_NUM_PROCS:-1}" \
    --check-unused-sessions "${STM_VIS_CHECK_UNUSED_SESSIONS_MS:-10000}" \
    --unused-session-lifetime "${STM_VIS_UNUSED_SESSION_LIFETIME_MS:-60000}" \
    --websocket-max-message-size "${STM_VIS_WEBSOCKET_MAX_MESSAGE_BYTES:-20971520}" \
    --log-level "${STM_VIS_LOG_LEVEL:-info}" \
    "$@"

# One --allow-websocket-origin per listed origin (split on commas and blanks).
old_ifs="$IFS"
IFS=', '
for origin in $origins; do
    set -- "$@" --allow-websocket-origin "$origin"
done
IFS="$old_ifs"

if [ -n "${STM_VIS_PREFIX:-}" ]; then
    set -- "$@" --prefix "$STM_VIS_PREFIX"
fi
if [ -n "${STM_VIS_NUM_THREADS:-}" ]; then
    set -- "$@" --num-threads "$STM_VIS_NUM_THREADS"
fi
if [ "${STM_VIS_USE_XHEADERS:-0}" = 1 ]; then
    set -- "$@" --use-xheaders
fi
if [ "${STM_VIS_ADMIN:-0}" = 1 ]; then
    set -- "$@" --admin
fi
if [ -n "${STM_VIS_BASIC_AUTH:-}" ]; then
    if [ -z "${STM_VIS_COOKIE_SECRET:-}" ]; then
        echo "serve.sh: STM_VIS_BASIC_AUTH needs STM_VIS_COOKIE_SECRET" >&2
        exit 2
    fi
    if [ ! -r "$STM_VIS_BASIC_AUTH" ]; then
        echo "serve.sh: credentials file $STM_VIS_BASIC_AUTH is not readable" >&2
        exit 2
    fi
    set -- "$@" --basic-auth "$STM_VIS_BASIC_AUTH"
fi
if [ -n "${STM_VIS_COOKIE_SECRET:-}" ]; then
    # Handed over in the environment, not argv, so that `ps` does not show it.
    PANEL_COOKIE_SECRET="$STM_VIS_COOKIE_SECRET"
    export PANEL_COOKIE_SECRET
fi

# Memory allocator. With CPython's own (pymalloc), a closed session's objects leave their 1 MiB
# arenas pinned by a few survivors: after 20 sessions had closed and app/memory.py had collected
# them, 112 MB sat in unused pools and RSS stayed 58 % above idle. glibc malloc gives it back
# but slowed the loaded server below the asked rate. jemalloc does both: PYTHONMALLOC=malloc
# routes Python's objects to it, and its background thread returns freed pages within ~1 s even
# when the server is idle (benchmarks/load.py: +6 % of idle after close; deploy/README.md).
allocator="${STM_VIS_ALLOCATOR:-auto}"
if [ "$allocator" = auto ]; then
    allocator=pymalloc
    for lib in /usr/lib/*-linux-gnu/libjemalloc.so.2 /usr/lib/libjemalloc.so.2; do
        if [ -r "$lib" ]; then allocator="$lib"; break; fi
    done
fi
if [ "$allocator" != pymalloc ]; then
    if [ ! -r "$allocator" ]; then
        echo "serve.sh: STM_VIS_ALLOCATOR=$allocator is not a readable library (or 'auto', 'pymalloc')" >&2
        exit 2
    fi
    LD_PRELOAD="$allocator${LD_PRELOAD:+:$LD_PRELOAD}"
    PYTHONMALLOC=malloc
    MALLOC_CONF="${MALLOC_CONF:-background_thread:true,dirty_decay_ms:1000,muzzy_decay_ms:0}"
    export LD_PRELOAD PYTHONMALLOC MALLOC_CONF
fi

if [ "${STM_VIS_DRY_RUN:-0}" = 1 ]; then
    printf '%s\n' panel serve "${STM_VIS_APP:-app}" "$@"
    exit 0
fi
exec panel serve "${STM_VIS_APP:-app}" "$@"
