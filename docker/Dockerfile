# nbrdf-explorer app image: FastAPI + moderngl on headless EGL (Mesa llvmpipe, or the GPU's EGL).
# Build from the repo root:  docker build -f docker/Dockerfile -t nbrdf-explorer .
# The project is installed by scripts/install.sh, the same script `make run` uses.

FROM python:3.11-slim-bookworm AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 NBRDF_VENV=/opt/venv
WORKDIR /app
COPY pyproject.toml README.md constraints.txt ./
COPY scripts ./scripts
COPY training ./training
COPY server ./server
COPY web ./web
# same install script as `make run`: Debian packages when missing, the venv, the project
RUN bash scripts/install.sh

FROM python:3.11-slim-bookworm AS runtime
ENV NBRDF_VENV=/opt/venv \
    PATH=/opt/venv/bin:$PATH \
    NBRDF_DATA_DIR=/data \
    MESA_SHADER_CACHE_DIR=/tmp/mesa \
    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so \
    PYTHONUNBUFFERED=1
WORKDIR /app
COPY scripts/install_system_deps.sh ./scripts/install_system_deps.sh
# runtime Debian packages only (EGL/Mesa, LLVM for Mitsuba), through the same script
RUN bash scripts/install_system_deps.sh && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/venv /opt/venv
COPY --from=build /app /app
RUN groupadd --gid 10001 nbrdf && useradd --create-home --uid 10001 --gid 10001 nbrdf \
    && mkdir -p /data && chown 10001:10001 /data
USER 10001:10001
VOLUME ["/data"]
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
  CMD ["python", "-c", "import urllib.request,sys; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=4).status == 200 else 1)"]
ENTRYPOINT ["nbrdf"]
CMD ["serve", "--host", "0.0.0.0", "--port", "8000"]
