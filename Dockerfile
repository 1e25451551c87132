# syntax=docker/dockerfile:1
# Build: dependencies first (cached while Cargo.toml and Cargo.lock are unchanged).
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
# build.rs reads openapi.yaml (the MCP tools' schemas come from it).
COPY Cargo.toml Cargo.lock build.rs openapi.yaml ./
COPY crates/core/Cargo.toml crates/core/
RUN mkdir -p src crates/core/src && echo 'fn main() {}' > src/main.rs \
 && touch src/lib.rs crates/core/src/lib.rs \
 && cargo build --release --locked \
 && rm -rf src crates/core/src
COPY crates crates
COPY src src
COPY migrations migrations
COPY examples examples
RUN touch src/main.rs src/lib.rs crates/core/src/lib.rs && cargo build --release --locked

# Run: a slim image, a non-root user, the database on a volume.
FROM debian:bookworm-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends curl ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /data implicit-goals \
 && mkdir -p /data && chown implicit-goals /data
COPY --from=build /src/target/release/implicit-goals /usr/local/bin/implicit-goals
USER implicit-goals
VOLUME ["/data"]
ENV IMPLICIT_GOALS_ADDR=0.0.0.0:8080 \
    DATABASE_URL=sqlite:///data/implicit-goals.db
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["implicit-goals"]
CMD ["serve"]
