# chaindyn — multi-stage image on debian:bookworm-slim (BuildKit: DOCKER_BUILDKIT=1 with
# Debian's docker.io 20.10, or a Docker >= 23 CLI with its buildx plugin: docs/deploy.md).
#   DOCKER_BUILDKIT=1 docker build -t chaindyn .
#   docker run --rm -p 8080:8080 -v chaindyn-data:/var/lib/chaindyn/data chaindyn
#   docker run --rm -e CHAINDYN_PORT=9000 -e CHAINDYN_THREADS=16 -p 9000:9000 chaindyn
#
# Configuration is by environment (CHAINDYN_<FLAG>, see `chaindyn-server --help`); arguments
# after the image name are flags and win over the environment. The health check follows
# CHAINDYN_PORT. docs/deploy.md: what tests/deploy/image.sh proves, the size breakdown.

# Where the binaries come from: `build` (the stage below: compile and test inside the image,
# the default) or `prebuilt` (a context with prebuilt/chaindyn-server, prebuilt/chaindyn-meshconv and prebuilt/chaindyn-renderer,
# compiled on a bookworm host with -DCHAINDYN_NATIVE=OFF: CHAINDYN_IMAGE_BINARIES=DIR
# tests/deploy/image.sh, by hand). BuildKit builds only the stage asked for. CI builds the
# default, as the README does.
ARG CHAINDYN_BINARIES=build

# ---- build: compile and run the unit tests (no benchmarks, DART, chromium, clang) ----------
FROM debian:bookworm-slim AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN scripts/install-deps.sh --build \
 && apt-get install -y -qq --no-install-recommends ccache \
 && rm -rf /var/lib/apt/lists/*
COPY . .
# The ccache directory is a BuildKit cache mount: it outlives the build, so a rebuild after a
# source change recompiles only what changed. CHAINDYN_NATIVE=OFF: portable x86-64-v2 code.
# --build-arg CHAINDYN_TESTS=0 skips ctest.
ARG CHAINDYN_TESTS=1
RUN --mount=type=cache,id=chaindyn-ccache,target=/root/.cache/ccache \
    export CCACHE_DIR=/root/.cache/ccache CCACHE_MAXSIZE=2G \
 && cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCHAINDYN_NATIVE=OFF \
          -DCHAINDYN_BUILD_BENCH=OFF -DCHAINDYN_WITH_DART=OFF \
          -DCMAKE_CXX_COMPILER_LAUNCHER=ccache > /dev/null \
 && cmake --build build -j"$(nproc)" \
 && if [ "$CHAINDYN_TESTS" != 0 ]; then ctest --test-dir build --output-on-failure -j"$(nproc)"; fi \
 && ccache --show-stats

# ---- prebuilt: the binaries from the build context, at the paths the build stage leaves them --
FROM scratch AS prebuilt
COPY prebuilt/chaindyn-server /src/build/server/chaindyn-server
COPY prebuilt/chaindyn-meshconv /src/build/meshconv/chaindyn-meshconv
COPY prebuilt/chaindyn-renderer /src/build/render/chaindyn-renderer

FROM ${CHAINDYN_BINARIES} AS binaries

# ---- runtime: the server binary, its shared libraries, tini and robots/ ----------------------
FROM debian:bookworm-slim AS runtime
COPY scripts/install-deps.sh /tmp/install-deps.sh
# No documentation, manual pages or translations from the packages (the copyright files stay).
RUN printf '%s\n' 'path-exclude=/usr/share/doc/*' 'path-include=/usr/share/doc/*/copyright' \
      'path-exclude=/usr/share/man/*' 'path-exclude=/usr/share/info/*' \
      'path-exclude=/usr/share/locale/*' 'path-exclude=/usr/share/lintian/*' \
      > /etc/dpkg/dpkg.cfg.d/chaindyn-slim \
 && /tmp/install-deps.sh --runtime \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log /tmp/install-deps.sh \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/chaindyn --no-create-home chaindyn \
 && mkdir -p /var/lib/chaindyn/data && chown -R chaindyn:chaindyn /var/lib/chaindyn
COPY --from=binaries /src/build/server/chaindyn-server /usr/local/bin/chaindyn-server
# The mesh converter and the renderer processes sit next to the server, where it looks for them.
COPY --from=binaries /src/build/meshconv/chaindyn-meshconv /usr/local/bin/chaindyn-meshconv
COPY --from=binaries /src/build/render/chaindyn-renderer /usr/local/bin/chaindyn-renderer
COPY deploy/healthcheck.sh /usr/local/bin/chaindyn-healthcheck
COPY robots /opt/chaindyn/robots
USER chaindyn
# MALLOC_ARENA_MAX=2: glibc's per-thread malloc arenas (up to 8 per core) keep growing resident
# memory under sustained load; two arenas hold it flat at the same throughput (docs/load.md).
ENV CHAINDYN_HOST=0.0.0.0 \
    CHAINDYN_PORT=8080 \
    CHAINDYN_ROBOTS=/opt/chaindyn/robots \
    CHAINDYN_PACKAGE_PATH=/opt/chaindyn/robots \
    CHAINDYN_DATA=/var/lib/chaindyn/data \
    MALLOC_ARENA_MAX=2
EXPOSE 8080
VOLUME ["/var/lib/chaindyn/data"]
# GET /healthz on $CHAINDYN_PORT (bash's /dev/tcp: no curl and its libraries in the image).
# The start period covers the start-up's mesh conversions: three replicas starting at once on a
# loaded 2-core machine listened after ~40 s (failures inside it do not count; the first success
# ends it).
HEALTHCHECK --interval=10s --timeout=3s --start-period=60s --retries=3 \
  CMD ["/usr/local/bin/chaindyn-healthcheck"]
# tini is PID 1: it forwards docker stop's SIGTERM to the server and reaps any child process.
# No CMD: flags given to `docker run IMAGE --flag value` are appended and win over ENV.
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/bin/tini", "--", "/usr/local/bin/chaindyn-server"]
