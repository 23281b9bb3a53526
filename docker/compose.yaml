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
      NBRDF_DB_PATH: ${NBRDF_DB_PATH:-/data/saved_materials.sqlite3}
      NBRDF_MAX_RENDER_SIZE: ${NBRDF_MAX_RENDER_SIZE:-1024}
      NBRDF_RENDER_CACHE: ${NBRDF_RENDER_CACHE:-true}
      # after `--profile train`, serve the retrained bundle: NBRDF_BUNDLE_DIR=/data/bundle
      NBRDF_BUNDLE_DIR: ${NBRDF_BUNDLE_DIR:-/app/training/default_bundle}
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
    command:
      - >-
        nbrdf data fetch --data-dir /data &&
        nbrdf train-ae --data-dir /data --out /data/runs/ae --bundle-dir /data/bundle &&
        nbrdf is-labels --data-dir /data -o /data/bundle/is_labels.json

volumes:
  nbrdf-data:
