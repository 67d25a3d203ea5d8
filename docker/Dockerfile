# slosh-cosim service image: slim Python, the package, the built FMU and compiled kernels.
# Mirrors .ci/run: gcc + libc6-dev from Debian, then pip install of the package (here without
# the test extra and not editable). Build from the repository root:
#   docker build -f docker/Dockerfile -t slosh-cosim:0.1.0 .
# NOT BUILT OR RUN HERE (no Docker engine on the development machines).
FROM python:3.11.7-slim-bookworm

ENV PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PIP_NO_CACHE_DIR=1 \
    PYTHONUNBUFFERED=1 \
    SLOSH_COSIM_CACHE=/opt/slosh-cosim-cache \
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1

# the FMU and the pendulum kernels are compiled from C (as in .ci/run)
RUN apt-get update -q \
    && apt-get install -y -q --no-install-recommends gcc libc6-dev \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /src
COPY pyproject.toml README.md ./
COPY cosim ./cosim
COPY adapters ./adapters
COPY fmu ./fmu
COPY scenarios ./scenarios
RUN pip install .

# build the FMU and the C kernels into the image's cache (a smoke run compiles both)
RUN slosh-cosim fmu build \
    && slosh-cosim run scenarios/smoke.yaml --out /tmp/smoke --quiet --no-plot \
    && rm -rf /tmp/smoke \
    && chmod -R a+rX "$SLOSH_COSIM_CACHE"

RUN useradd --create-home --uid 1000 slosh && mkdir -p /data /shared && chown slosh /data /shared
USER slosh
WORKDIR /data
EXPOSE 5570 5571 8080
# A container is not loopback to its clients: bind all interfaces, which needs
# --allow-remote and a token (>= 16 characters) in SLOSH_COSIM_TOKEN; without it serve refuses to start.
CMD ["slosh-cosim", "serve", "--dir", "/data/service", "--host", "0.0.0.0", "--allow-remote", "--port", "5570", "--http", "0.0.0.0:8080"]
