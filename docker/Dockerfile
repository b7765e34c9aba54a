# nullspace server image. Build from the repository root:
#   docker build -f docker/Dockerfile -t nullspace .
#   docker run -p 8080:8080 -e NULLSPACE_TOKEN=change-me -v nullspace-data:/data nullspace
# Multi-stage: the Rust toolchain stays in the builder; the runtime is Debian slim + one binary.

FROM rust:1.95-bookworm AS builder
WORKDIR /src
# Dependencies first, so source edits do not rebuild them (a dummy target fetches and builds).
COPY Cargo.toml Cargo.lock ./
RUN mkdir -p src benches examples \
    && echo 'fn main() {}' > src/main.rs \
    && echo '' > src/lib.rs \
    && for b in step free_floating sim; do echo 'fn main() {}' > benches/$b.rs; done \
    && cargo build --release --locked --bin nullspace || true
COPY . .
# The dummy build left stale fingerprints for the crate itself: touch the sources.
RUN touch src/main.rs src/lib.rs && cargo build --release --locked --bin nullspace

FROM debian:bookworm-slim AS runtime
RUN apt-get update \
    && apt-get install -y --no-install-recommends ca-certificates tini \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin nullspace \
    && mkdir -p /data /opt/nullspace \
    && chown nullspace:nullspace /data
COPY --from=builder /src/target/release/nullspace /usr/local/bin/nullspace
# The example scenarios (also built into the binary: GET /api/v1/examples).
COPY api/examples /opt/nullspace/examples
COPY api/openapi.json api/asyncapi.yaml /opt/nullspace/
USER nullspace
WORKDIR /data
VOLUME ["/data"]
EXPOSE 8080
ENV RUST_LOG=info
# Not loopback, so the server refuses to start without NULLSPACE_TOKEN (set it at run time).
ENTRYPOINT ["/usr/bin/tini", "--", "nullspace"]
CMD ["serve", "--addr", "0.0.0.0:8080", "--data", "/data"]
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s \
    CMD ["/bin/bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /healthz HTTP/1.0\\r\\n\\r\\n' >&3 && grep -q '\"ok\"' <&3"]
