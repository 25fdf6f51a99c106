# ThrottleLab demo image: the backend, the dashboard and one simulated throttle unit.
#
#   docker compose -f docker/compose.yaml up          # then http://localhost:8000
#   docker build -f docker/Dockerfile -t throttlelab .  # build context: the repository root
#
# Stage 1 builds the dashboard (frontend/, Vite) into /frontend/dist with Node; stage 2 is
# a slim Python image with the project installed by pip, run as a non-root user, with the
# data directory (SQLite store, JWT secret, traces) on a volume at /data.
#
# The dashboard's typed API client (frontend/src/api/schema.d.ts) is generated from
# frontend/openapi.json and committed, so stage 1 needs no Python; regenerate both with
# `bash scripts/frontend.sh gen` when the API changes.

# ---- stage 1: the dashboard -------------------------------------------------------------
FROM node:20-slim AS frontend
WORKDIR /frontend
# dependencies first, so that source edits do not re-run npm ci
COPY frontend/package.json frontend/package-lock.json ./
RUN npm ci --no-audit --no-fund --loglevel=error
COPY frontend/ ./
RUN npm run build

# ---- stage 2: the application -----------------------------------------------------------
FROM python:3.11-slim AS app
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /opt/throttlelab
# README.md: pyproject names it as the package's readme, the build needs it
COPY pyproject.toml README.md ./
COPY core/ core/
COPY hardware/ hardware/
COPY app/ app/
RUN pip install . && rm -rf build *.egg-info
COPY --from=frontend /frontend/dist /opt/throttlelab/frontend/dist

RUN useradd --create-home --uid 10001 --user-group throttlelab \
    && mkdir -p /data \
    && chown throttlelab:throttlelab /data
# THROTTLELAB_FRONTEND_DIR: the installed package cannot find the dashboard next to its
# sources (it lives in site-packages); NUMBA_CACHE_DIR: site-packages is not writable by
# the non-root user, numba caches its compiled kernels here instead
ENV THROTTLELAB_DATA_DIR=/data \
    THROTTLELAB_FRONTEND_DIR=/opt/throttlelab/frontend/dist \
    NUMBA_CACHE_DIR=/home/throttlelab/.cache/numba
VOLUME ["/data"]
USER throttlelab
WORKDIR /data
EXPOSE 8000
# numba compiles the control kernels on the first start: give it a minute
HEALTHCHECK --interval=15s --timeout=5s --start-period=90s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4).status == 200 else 1)"]
CMD ["throttlelab", "serve", "--host", "0.0.0.0", "--port", "8000", "--sim-units", "1", "--demo"]
