# granflow on Debian 13 (trixie, the current stable): the same install script as the README and CI.
FROM debian:trixie
RUN apt-get update -q && apt-get install -y -q --no-install-recommends sudo ca-certificates && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/granflow
COPY . .
RUN bash scripts/install.sh && rm -rf /var/lib/apt/lists/*
ENV PATH=/opt/granflow/.venv/bin:$PATH OPENBLAS_NUM_THREADS=1
ENTRYPOINT ["granflow"]
CMD ["--help"]
