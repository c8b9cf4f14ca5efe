# Taskstack: `taskstack serve` — REST API + WebSocket telemetry (8000) and the Viser 3D scene (8080).
#
#   docker build -t taskstack .
#   docker run --rm -p 8000:8000 -p 8080:8080 taskstack
#
# Stage 1 builds the web UI when webui/package.json exists (otherwise an empty dist: the API then
# serves a small page at / linking /docs and the scene). Stage 2 installs the Python package.

FROM node:20-slim AS webui
WORKDIR /src
COPY . .
RUN if [ -f webui/package.json ]; then \
        cd webui && npm ci && npm run build; \
    else \
        mkdir -p webui/dist; \
    fi

FROM python:3.11-slim
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    TASKSTACK_WEBUI_DIST=/app/webui/dist
WORKDIR /app
COPY pyproject.toml README.md ./
COPY tasks ./tasks
COPY server ./server
COPY benchmarks ./benchmarks
RUN pip install . mjviser
COPY --from=webui /src/webui/dist ./webui/dist
EXPOSE 8000 8080
CMD ["taskstack", "serve", "--host", "0.0.0.0", "--port", "8000", "--viser-port", "8080"]
