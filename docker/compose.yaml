# The job service, a Dask scheduler and two Dask workers, all from the service image.
#   SLOSH_COSIM_TOKEN=$(openssl rand -hex 16) docker compose -f docker/compose.yaml up --build
# Sweeps from the host:  slosh-cosim sweep SWEEP.yaml --scheduler tcp://127.0.0.1:8786 --out /path/shared
# (the sweep's --out must be a directory the workers see at the same path: the `shared` volume
# mounted at /shared; run the sweep command inside a container to be sure:
#   docker compose -f docker/compose.yaml exec service slosh-cosim sweep /src/scenarios/sweeps/smoke_sweep.yaml \
#       --scheduler tcp://scheduler:8786 --out /shared/sweeps/smoke)
# NOT RUN HERE (no Docker engine on the development machines).
name: slosh-cosim

x-image: &image
  image: slosh-cosim:0.1.0
  build:
    context: ..
    dockerfile: docker/Dockerfile
  volumes:
    - shared:/shared

services:
  service:
    <<: *image
    environment:
      SLOSH_COSIM_TOKEN: ${SLOSH_COSIM_TOKEN:?set SLOSH_COSIM_TOKEN (>= 16 characters)}
    command: ["slosh-cosim", "serve", "--dir", "/shared/service", "--host", "0.0.0.0", "--allow-remote",
              "--port", "5570", "--workers", "2"]
    ports:
      - "127.0.0.1:5570:5570"
      - "127.0.0.1:5571:5571"
      - "127.0.0.1:8080:8080"   # the web dashboard (serve --http)

  scheduler:
    <<: *image
    command: ["dask", "scheduler", "--host", "0.0.0.0", "--port", "8786", "--dashboard-address", ":8787"]
    ports:
      - "127.0.0.1:8786:8786"
      - "127.0.0.1:8787:8787"

  worker1:
    <<: *image
    command: ["dask", "worker", "tcp://scheduler:8786", "--nworkers", "1", "--nthreads", "1", "--name", "worker1"]
    depends_on: [scheduler]

  worker2:
    <<: *image
    command: ["dask", "worker", "tcp://scheduler:8786", "--nworkers", "1", "--nthreads", "1", "--name", "worker2"]
    depends_on: [scheduler]

volumes:
  shared:
