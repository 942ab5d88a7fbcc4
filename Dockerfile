# chaindyn — multi-stage image on debian:bookworm-slim.
#   docker build -t chaindyn .
#   docker run --rm -p 8080:8080 -v chaindyn-data:/var/lib/chaindyn/data chaindyn
#
# The build stage uses the same scripts/install-deps.sh as the README and CI, builds for a
# portable x86-64 level (CHAINDYN_NATIVE=OFF: no -march=native) and runs the test suite.
# The runtime stage carries only the server binary, its runtime libraries and robots/.

FROM debian:bookworm-slim AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCHAINDYN_NATIVE=OFF -DCHAINDYN_WITH_DART=OFF \
 && cmake --build build -j"$(nproc)" \
 && ctest --test-dir build --output-on-failure -j"$(nproc)"

FROM debian:bookworm-slim AS runtime
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/chaindyn --no-create-home chaindyn \
 && mkdir -p /var/lib/chaindyn/data && chown -R chaindyn:chaindyn /var/lib/chaindyn
COPY --from=build /src/build/server/chaindyn-server /usr/local/bin/chaindyn-server
COPY robots /opt/chaindyn/robots
USER chaindyn
ENV CHAINDYN_HOST=0.0.0.0 \
    CHAINDYN_PORT=8080 \
    CHAINDYN_ROBOTS=/opt/chaindyn/robots \
    CHAINDYN_PACKAGE_PATH=/opt/chaindyn/robots \
    CHAINDYN_DATA=/var/lib/chaindyn/data \
    MALLOC_ARENA_MAX=2
# MALLOC_ARENA_MAX=2: glibc's per-thread malloc arenas (up to 8 per core) kept growing resident
# memory under the soak (276 -> 321 MiB over 15 min at 64 connections); with 2 arenas the same
# mix holds 166 -> 172 MiB at the same throughput (docs/load.md).
EXPOSE 8080
VOLUME ["/var/lib/chaindyn/data"]
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["curl", "-fsS", "-o", "/dev/null", "http://127.0.0.1:8080/healthz"]
ENTRYPOINT ["/usr/local/bin/chaindyn-server"]
CMD ["--host", "0.0.0.0", "--port", "8080"]
