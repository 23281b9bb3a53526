# Local deployment:  docker compose -f docker/compose.yaml up      -> http://127.0.0.1:8000
# Training profile:  docker compose -f docker/compose.yaml --profile train run --rm train
services:
  app:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: nbrdf-explorer:latest
    ports:
      - "127.0.0.1:8000:8000"
    environment:
      NBRDF_DATA_DIR: /data
      NBRDF_DB_PATH: ${NBRDF_DB_PATH:-/data/library.sqlite}
      NBRDF_MAX_RENDER_SIZE: ${NBRDF_MAX_RENDER_SIZE:-1024}
      NBRDF_LOG_LEVEL: ${NBRDF_LOG_LEVEL:-info}
    volumes:
      - nbrdf-data:/data
    restart: unless-stopped
    stop_grace_period: 20s

  train:
    image: nbrdf-explorer:latest
    profiles: ["train"]
    environment:
      NBRDF_DATA_DIR: /data
    volumes:
      - nbrdf-data:/data
    entrypoint: ["/bin/sh", "-c"]
    command: ["nbrdf data fetch && nbrdf train-ae --data-dir /data --out /data/bundle"]

volumes:
  nbrdf-data:
