# The PDR console server (issue 5) in a container: `docker-compose up`, then
# http://localhost:8000 (the dashboard; API documentation at /api/docs).
#
# Data (SQLite database, recordings, maps) lives in the named volume pdr-data. Set the
# operator token with PDR_OPERATOR_TOKEN (in the environment or an .env file); when unset the
# server generates one and prints it in its log (`docker-compose logs pdr`). Every setting of
# pdr.server.config.ServerConfig can be set the same way (PDR_CORS_ORIGINS, PDR_MAX_UPLOAD_BYTES,
# PDR_STALE_AFTER_S, ...). To reach a real iNEMO board, pass its port through with `devices:`.
services:
  pdr:
    image: python:3.11-slim
    working_dir: /app
    volumes:
      - ./:/app
      - pdr-venv:/venv
      - pdr-data:/data
    environment:
      PDR_DATA_DIR: /data
      PDR_HOST: 0.0.0.0
      PDR_PORT: "8000"
      PDR_OPERATOR_TOKEN: ${PDR_OPERATOR_TOKEN:-}
      PDR_CORS_ORIGINS: ${PDR_CORS_ORIGINS:-}
      # the port is published on the host's loopback only: answer only to its names (DNS
      # rebinding); set the names it is reached by when publishing it elsewhere
      PDR_ALLOWED_HOSTS: "${PDR_ALLOWED_HOSTS:-localhost,127.0.0.1,[::1]}"
      PDR_BUNDLED_MAPS: /app/maps
      PDR_BUNDLED_RECORDINGS: /app/recordings
      PDR_FRONTEND_DIST: /app/frontend/dist
    ports:
      - "127.0.0.1:8000:8000"
    # devices:
    #   - /dev/ttyACM0:/dev/ttyACM0
    command: >
      sh -c "python -m venv /venv && /venv/bin/pip install --quiet /app/backend &&
             exec /venv/bin/pdr serve --host 0.0.0.0 --port 8000 --data /data"
    healthcheck:
      test: ["CMD", "/venv/bin/python", "-c",
             "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/health')"]
      interval: 30s
      timeout: 5s
      start_period: 120s
      retries: 3
    restart: unless-stopped
volumes:
  pdr-venv:
  pdr-data:
