# The image deploy/k8s/*.yaml run: `swarmfind` on PATH, the scenarios at
# /opt/swarmfind/scenarios. Build it from the repository root:
#
#   docker build -t swarmfind:0.1.0 .
#
# (the tag the manifests name; push it where your cluster pulls from and change
# `image:` in deploy/k8s/*.yaml to match). Two stages: the release build in the
# Rust image, then a slim Debian with only the binary and the scenarios (the
# binary needs nothing beyond glibc and libgcc_s). Not built in this project's CI:
# its machines reach no registry of base images.

# --- build ---
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY crates ./crates
COPY python ./python
COPY benches ./benches
COPY examples ./examples
COPY scenarios ./scenarios
RUN cargo build --release --locked --bin swarmfind \
    && strip target/release/swarmfind

# --- runtime ---
FROM debian:bookworm-slim
COPY --from=build /src/target/release/swarmfind /usr/local/bin/swarmfind
COPY scenarios /opt/swarmfind/scenarios
# Runs as an unprivileged user; the sweep's volume must be writable by it (uid 10001).
RUN useradd --uid 10001 --no-create-home --shell /usr/sbin/nologin swarmfind
USER 10001
WORKDIR /data
ENTRYPOINT ["swarmfind"]
CMD ["--help"]
