# ThrottleLab demo image: the backend, the dashboard and one simulated throttle unit.
#
#   docker compose -f docker/compose.yaml up          # then http://localhost:8000
#   docker build -f docker/Dockerfile -t throttlelab .  # build context: the repository root
#
# Stage "frontend" builds the dashboard (frontend/, Vite) with Node; stage "app" is a slim
# Python image with the project installed by pip into a virtual environment, run as a
# non-root user, with the data directory (SQLite store, JWT secret, traces) on a volume at
# /data.
#
# The same definition builds without any registry or package index (scripts/container.sh
# does this with podman on a machine that has neither):
#   --build-arg PYTHON_IMAGE=IMAGE      a base with python3 and its venv module (3.11) in
#                                       place of python:3.11-slim (e.g. a debootstrap import)
#   --build-context dashboard=frontend/dist    a dashboard built on the host by
#                                       `bash scripts/frontend.sh build`; the Node stage is
#                                       then not built (nor its image pulled)
#   --build-context wheels=DIR          a wheelhouse (`pip wheel`) holding every requirement
#                                       and setuptools/wheel; pip then installs from it alone
# A named build context replaces the stage of the same name (Docker BuildKit and podman
# alike), so without these options the stages below are what gets built. BuildKit (Docker's
# default builder since 23.0) or podman/buildah: the app stage uses RUN --mount.
#
# The dashboard's typed API client (frontend/src/api/schema.d.ts, not in git) is generated
# by `npm run build` from the committed frontend/openapi.json, and the telemetry record's
# type (frontend/src/lib/telemetry.record.ts) is committed, so the frontend stage needs no
# Python; `bash scripts/frontend.sh gen` regenerates all three from the backend.

ARG PYTHON_IMAGE=python:3.11-slim
ARG NODE_IMAGE=node:20-slim

# ---- the dashboard, built with Node -----------------------------------------------------
FROM ${NODE_IMAGE} AS frontend
WORKDIR /frontend
# dependencies first, so that source edits do not re-run npm ci
COPY frontend/package.json frontend/package-lock.json ./
RUN npm ci --no-audit --no-fund --loglevel=error
COPY frontend/ ./
RUN npm run build

# ---- the built dashboard alone (what --build-context dashboard=DIR replaces) ------------
FROM scratch AS dashboard
COPY --from=frontend /frontend/dist/ /

# ---- the wheelhouse: empty, so pip uses PyPI (what --build-context wheels=DIR replaces) --
FROM scratch AS wheels

# ---- the application --------------------------------------------------------------------
FROM ${PYTHON_IMAGE} AS app
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    VIRTUAL_ENV=/opt/throttlelab/venv \
    PATH=/opt/throttlelab/venv/bin:$PATH
WORKDIR /opt/throttlelab
# A virtual environment: the same on python:3.11-slim and on a Debian base, whose system
# Python refuses pip installs (PEP 668). A wheelhouse with wheels in it is the only source
# (--no-index); the empty default lets pip use PyPI. The requirements first, read from
# pyproject.toml, so that source edits do not reinstall them.
COPY pyproject.toml ./
RUN --mount=type=bind,from=wheels,target=/wheels \
    python3 -m venv "$VIRTUAL_ENV" \
    && if [ -n "$(ls -A /wheels)" ]; then index="--no-index"; else index=""; fi \
    && python -c "import tomllib; print(*tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies'], sep='\n')" > /tmp/requirements.txt \
    && pip install $index --find-links /wheels -r /tmp/requirements.txt \
    && rm /tmp/requirements.txt
# README.md: pyproject names it as the package's readme, the build needs it
COPY README.md ./
COPY core/ core/
COPY hardware/ hardware/
COPY app/ app/
RUN --mount=type=bind,from=wheels,target=/wheels \
    if [ -n "$(ls -A /wheels)" ]; then index="--no-index"; else index=""; fi \
    && pip install $index --find-links /wheels --no-deps . \
    && rm -rf build *.egg-info
COPY --from=dashboard / /opt/throttlelab/frontend/dist/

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
