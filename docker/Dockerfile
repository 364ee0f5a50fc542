# metarl on Debian 12: the same install script and build as .ci/run and the README.
#   docker build -f docker/Dockerfile -t metarl .
#   docker run --rm -v "$PWD/runs:/metarl/runs" metarl train --config configs/tiger_s08/rl2.json --out runs/tiger_s08
FROM debian:12
WORKDIR /metarl
COPY scripts/install.sh scripts/install.sh
RUN bash scripts/install.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN bash scripts/build.sh -DMETARL_BUILD_TESTS=OFF -DMETARL_BUILD_BENCH=OFF
ENTRYPOINT ["/metarl/build/metarl"]
CMD ["--help"]
