# syntax=docker/dockerfile:1
# Build: the dependencies first, in a layer made from the manifests, the lock
# file, build.rs and openapi.yaml alone, so that a change in the sources
# rebuilds the project's own crates and nothing else.
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
# build.rs reads openapi.yaml (the MCP tools' schemas come from it).
COPY Cargo.toml Cargo.lock build.rs openapi.yaml ./
COPY crates/core/Cargo.toml crates/core/
COPY crates/testkit/Cargo.toml crates/testkit/
# Empty files stand in for the sources: the library and binary roots (each
# workspace member's library too), and every [[bench]], [[test]] and
# [[example]] the manifests declare (cargo looks for their files even when
# it does not build them). /tmp/stubs lists
# them; they are removed once the dependencies are built, and so are the
# unpacked crate sources (over half the files of the build tree; cargo
# unpacks them again from its cache when it needs them).
RUN set -eu; \
    stub() { mkdir -p "$(dirname "$1")"; echo 'fn main() {}' > "$1"; echo "$1" >> /tmp/stubs; }; \
    stub src/main.rs; stub src/lib.rs; \
    for manifest in crates/*/Cargo.toml; do stub "$(dirname "$manifest")/src/lib.rs"; done; \
    for manifest in Cargo.toml crates/*/Cargo.toml; do \
      for target in $(awk -F '"' ' \
          function flush() { if (d) print (path ? path : d "/" name ".rs"); d = path = "" } \
          /^\[/ { flush() } \
          /^\[\[bench\]\]/ { d = "benches" } /^\[\[test\]\]/ { d = "tests" } /^\[\[example\]\]/ { d = "examples" } \
          d && /^name *=/ { name = $2 } d && /^path *=/ { path = $2 } \
          END { flush() }' "$manifest"); do \
        stub "$(dirname "$manifest")/$target"; \
      done; \
    done; \
    cargo build --release --locked; \
    xargs rm -f < /tmp/stubs; \
    rm -rf "${CARGO_HOME:-$HOME/.cargo}/registry/src"
# The sources: what .dockerignore lets through (src, crates, migrations,
# examples, benches), in one layer (each layer of a large build tree costs a
# copy of it on some storage drivers). COPY keeps the files' own times, which
# may be older than the stub build: touch the files that stood in for them so
# that cargo rebuilds them.
COPY . .
RUN xargs touch -c < /tmp/stubs && cargo build --release --locked \
 && rm -rf "${CARGO_HOME:-$HOME/.cargo}/registry/src"

# Run: a slim image, a non-root user, the database on a volume.
FROM debian:bookworm-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends curl ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --gid 10001 implicit-goals \
 && useradd --uid 10001 --gid 10001 --home-dir /data --no-create-home \
      --shell /usr/sbin/nologin implicit-goals \
 && mkdir -p /data && chown 10001:10001 /data
COPY --from=build /src/target/release/implicit-goals /usr/local/bin/implicit-goals
# Numeric, so that a runtime can tell it is not root (runAsNonRoot).
USER 10001:10001
VOLUME ["/data"]
ENV IMPLICIT_GOALS_ADDR=0.0.0.0:8080 \
    DATABASE_URL=sqlite:///data/implicit-goals.db
EXPOSE 8080
# The port follows IMPLICIT_GOALS_ADDR when it is changed at run time.
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD curl -fsS "http://127.0.0.1:${IMPLICIT_GOALS_ADDR##*:}/healthz" || exit 1
ENTRYPOINT ["implicit-goals"]
CMD ["serve"]
