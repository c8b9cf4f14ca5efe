# Taskstack: `taskstack serve` — REST API + WebSocket telemetry (8000) and the Viser 3D scene (8080).
#
#   docker build -t taskstack .
#   docker run --rm -p 8000:8000 -p 8080:8080 taskstack
#
# Stage 1 builds the web UI (with the API docs' assets) into server/web/; stage 2 installs the
# Python package, which ships that folder as package data (setup.py uses it as built).

FROM node:20-slim AS webui
WORKDIR /src
COPY webui ./webui
RUN cd webui && npm ci --no-audit --no-fund && npm run build

FROM python:3.11-slim
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1
WORKDIR /app
COPY pyproject.toml setup.py README.md ./
COPY tasks ./tasks
COPY server ./server
COPY benchmarks ./benchmarks
COPY --from=webui /src/server/web ./server/web
RUN pip install .
EXPOSE 8000 8080
CMD ["taskstack", "serve", "--host", "0.0.0.0", "--port", "8000", "--viser-port", "8080"]
