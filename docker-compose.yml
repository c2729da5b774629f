# Runs the PDR console in a container. Until the server lands (issue 5), the service
# analyses the bundled demo walk; data lives in named volumes.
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
    command: >
      sh -c "python -m venv /venv && /venv/bin/pip install --quiet /app/backend &&
             /venv/bin/pdr analyze /app/recordings/demo-synthetic-walk.csv"
volumes:
  pdr-venv:
  pdr-data:
